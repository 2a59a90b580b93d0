"""The velocity warp of large rotations on random cells: the warped scaling is rest to rest with consistent
derivatives, shorter than the plain S-curve, and its plan passes the verification of what the drivers execute."""

from unittest import mock

import numpy as np
from hypothesis import assume, given, settings

from merging_core import shortest_scaling
from merging_core.errors import ErrorCode, PlanningError
from merging_core.geodesic_path import GeodesicPath
from merging_core.path_warp import velocity_warp
from merging_core.planner import MergeSpec, plan_merge
from merging_core.shortest_scaling import time_optimal_scaling
from merging_core.time_scaling import WarpedScaling
from tests.cells import merges

LARGE_ROTATIONS = merges(angle=0.1, stroke=1.0)  # up to 0.1 rad per rotation-vector component, strokes +-1 m


def warped_path(merge) -> tuple:
    model, initial, target = merge
    path = GeodesicPath(model, initial, target)
    assume(velocity_warp(model, path) is not None)
    return model, path


@settings(max_examples=10)
@given(LARGE_ROTATIONS)
def test_the_warped_scaling_is_rest_to_rest_and_its_derivatives_are_those_of_s(merge):
    model, path = warped_path(merge)
    scaling = time_optimal_scaling(model, path).scaling
    assume(isinstance(scaling, WarpedScaling))
    t = np.linspace(0.0, scaling.duration, 200_001)
    s, sd, sdd, sddd = scaling.evaluate(t)
    assert s[0] == 0.0 and s[-1] == 1.0 and np.all(np.diff(s) >= 0.0)
    assert abs(sd[0]) + abs(sdd[0]) + abs(sd[-1]) + abs(sdd[-1]) < 1e-12
    step = t[1] - t[0]
    for value, rate in ((s, sd), (sd, sdd)):  # trapezoidal integration of each rate gives back its value
        integrated = value[0] + np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * step)])
        assert np.abs(integrated - value).max() <= 1e-6 * np.abs(value).max()
    interior = (t > 0.0) & (t < scaling.duration)
    switches = np.abs(t[:, None] - scaling.switch_times[None, :]).min(axis=1) > 2.0 * step
    smooth = interior[1:-1] & switches[1:-1]
    jerk = (sdd[2:] - sdd[:-2]) / (2.0 * step)  # away from the S-curve's jerk switches
    assert np.abs(jerk - sddd[1:-1])[smooth].max() <= 1e-4 * np.abs(sddd).max()


@settings(max_examples=10)
@given(LARGE_ROTATIONS)
def test_large_rotations_are_verified_and_not_slower_than_the_plain_s_curve(merge):
    model, path = warped_path(merge)
    _, initial, target = merge
    with mock.patch.object(shortest_scaling, "velocity_warp", return_value=None):
        plain = time_optimal_scaling(model, path).scaling
    warped = time_optimal_scaling(model, path).scaling
    assert warped.duration <= plain.duration
    try:
        verified = plan_merge(model, MergeSpec(initial, target))  # raises if what the drivers execute breaks a limit
    except PlanningError as error:
        assume(error.code not in (ErrorCode.OUT_OF_STROKE, ErrorCode.INFEASIBLE_LIMITS))
        raise
    assert verified.plan.duration <= plain.duration
