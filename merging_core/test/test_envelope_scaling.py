"""The envelope motion on random cells whose force limits sit just above the static load along the path: rest to
rest, what the drivers execute passes the 1 kHz verification (forces included), never slower than the S-curve, and
within 2 % of the second-order time optimum (an independent fine-grid integration under the same limits, the
velocity term of the forces and the curvature of the path left out: a looser problem) plus the jerk allowance.
(The benchmark's cases, against TOPP-RA with the velocity terms, are within 0.2 %; on random cells against this
looser reference 1.0102 was seen once, where both ramps of the acceleration reach the axis limit.)"""

from unittest import mock

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from merging_core import shortest_scaling
from merging_core.errors import ErrorCode, PlanningError
from merging_core.force_terms import force_terms
from merging_core.geodesic_path import GeodesicPath
from merging_core.planner import MergeSpec, plan_merge
from merging_core.shortest_scaling import FORCE_GRID, time_optimal_scaling
from merging_core.time_scaling import JerkProfileScaling
from tests.cells import cells, poses_near, with_force_limits

REFERENCE_GRID = 4001
OPTIMUM_FACTOR = 1.02  # of (the looser second-order optimum + the jerk allowance)


@st.composite
def force_binding_merges(draw):
    """A random cell and a move of >= 30 mm whose every axis force limit that varies along the path is 2 to 200
    times its largest change between the planner's force samples above its largest static load on the way."""
    model = draw(cells())
    initial, target = draw(poses_near(model, offset=0.06)), draw(poses_near(model, offset=0.06))
    assume(np.linalg.norm(initial.position - target.position) > 0.03)
    static = force_terms(model, GeodesicPath(model, initial, target), np.linspace(0.0, 1.0, FORCE_GRID)).static
    step = np.abs(np.diff(static, axis=0)).max(axis=0)  # the largest change between the planner's force samples
    varying = step > 1e-2  # N
    assume(varying.any())
    headroom = draw(st.floats(2.0, 200.0)) * step + 0.1  # N (within one step the planner refuses the merge)
    limits = np.where(varying, np.abs(static).max(axis=0) + headroom, model.axis_limit("f_max"))
    return with_force_limits(model, limits), initial, target


def second_order_optimum(model, path: GeodesicPath, velocity: float) -> float:
    """The shortest rest-to-rest time (s) of s under the axis acceleration and force limits at each of
    REFERENCE_GRID samples and s_dot <= velocity: the largest s_dot^2 reachable forward and backward."""
    s = np.linspace(0.0, 1.0, REFERENCE_GRID)
    first = np.abs(path.axis_derivatives(s).first)
    terms = force_terms(model, path, s)
    a, f = model.axis_limit("a_max"), model.axis_limit("f_max")
    with np.errstate(divide="ignore"):
        axis = np.where(first > 0.0, a / first, np.inf)
        push, pull = (f - terms.static) / np.abs(terms.accel), (f + terms.static) / np.abs(terms.accel)
    up = np.minimum(axis, np.where(terms.accel > 0.0, push, pull)).min(axis=1)
    down = np.minimum(axis, np.where(terms.accel > 0.0, pull, push)).min(axis=1)
    h = s[1] - s[0]
    forward, backward = np.empty_like(s), np.empty_like(s)
    forward[0] = backward[-1] = 0.0
    for k in range(1, len(s)):
        forward[k] = min(forward[k - 1] + 2.0 * h * up[k - 1], velocity**2)
        backward[-1 - k] = min(backward[-k] + 2.0 * h * down[-k], velocity**2)
    speed = np.sqrt(np.minimum(forward, backward))
    return float(np.sum(2.0 * h / (speed[1:] + speed[:-1])))


@settings(max_examples=10)
@given(force_binding_merges())
def test_the_envelope_motion_is_verified_never_slower_and_within_two_percent_of_the_optimum(merge):
    model, initial, target = merge
    path = GeodesicPath(model, initial, target)
    try:
        verified = plan_merge(model, MergeSpec(initial, target))  # raises if what the drivers execute breaks a limit
    except PlanningError as error:
        assume(error.code != ErrorCode.OUT_OF_STROKE)
        raise
    scaling = verified.plan.segments[0].scaling
    assume(isinstance(scaling, JerkProfileScaling))  # (the S-curve, where the bounds hardly vary along the path)
    t = np.linspace(0.0, scaling.duration, 100_001)
    s, sd, sdd, _ = scaling.evaluate(t)
    assert s[0] == 0.0 and s[-1] == 1.0 and np.all(np.diff(s) >= 0.0)
    assert abs(sd[-1]) + abs(sdd[-1]) < 1e-12
    assert np.all(np.abs(verified.report.points.axis_force) <= model.axis_limit("f_max"))
    with mock.patch.object(shortest_scaling, "envelope_phases", return_value=None):
        s_curve = time_optimal_scaling(model, path).scaling
    assert scaling.duration <= s_curve.duration
    largest_rate = np.abs(path.axis_derivatives(np.linspace(0.0, 1.0, REFERENCE_GRID)).first).max(axis=0)
    moving = largest_rate > 0.0
    velocity = float(np.min(model.axis_limit("v_max")[moving] / largest_rate[moving]))
    allowance = float(np.max(model.axis_limit("a_max") / model.axis_limit("j_max")))
    optimum = second_order_optimum(model, path, velocity)
    assert scaling.duration <= OPTIMUM_FACTOR * (optimum + allowance), (scaling.duration, optimum, allowance)
