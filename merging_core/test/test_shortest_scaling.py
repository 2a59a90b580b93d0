"""The time-optimal profile is never slower than the paper's quintic on the same path and limits: random cells
(tests/cells.py), including ones whose z force limit sits just above the static load (force-binding)."""

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from merging_core.dynamics import axis_forces
from merging_core.errors import ErrorCode, PlanningError
from merging_core.planner import MergeSpec, plan_merge
from merging_core.pose import Pose
from tests.cells import merges, with_force_limits


def static_loads(model, poses) -> np.ndarray:
    """(12,) largest |static axis force| N over poses."""
    rotations = np.array([pose.rotation.as_matrix() for pose in poses])
    zeros = np.zeros((len(poses), 3))
    return np.abs(axis_forces(model, rotations, zeros, zeros, zeros, np.zeros((len(poses), 12)))).max(axis=0)


def duration(model, initial: Pose, target: Pose, profile: str) -> float:
    return plan_merge(model, MergeSpec(initial, target, profile=profile)).plan.duration


@settings(max_examples=12)
@given(merges(), st.sampled_from([None, 0.002, 0.02, 0.2]))
def test_time_optimal_is_never_slower_than_the_quintic(merge, headroom):
    model, initial, target = merge
    if headroom is not None:  # every z force limit that much above its largest static load on the way
        samples = [Pose(initial.position + (target.position - initial.position) * u, initial.rotation) for u in (0, 1)]
        static = static_loads(model, [*samples, target])
        f_max = model.axis_limit("f_max").copy()
        f_max[2::3] = static[2::3] * (1.0 + headroom) + 50.0
        model = with_force_limits(model, f_max)
    try:
        quintic = duration(model, initial, target, "quintic")
    except PlanningError as error:
        assume(error.code != ErrorCode.INFEASIBLE_LIMITS)  # a static load above its limit somewhere on the way
        raise
    optimal = duration(model, initial, target, "time_optimal")
    assert optimal <= quintic * (1.0 + 1e-9), (optimal, quintic)
