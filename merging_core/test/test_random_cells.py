"""Properties of planning on random cells (tests/cells.py): no symmetry of the shipped cell to hide a bug."""

import numpy as np
import pytest
import yaml
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from merging_core.dynamics import ball_joint_forces, null_space_projector, structure_matrix
from merging_core.errors import ErrorCode, PlanningError
from merging_core.force_terms import force_terms
from merging_core.geodesic_path import GeodesicPath
from merging_core.planner import MergeSpec, plan_merge
from merging_core.shortest_scaling import FORCE_GRID
from merging_core.system_model import ConfigError, model_from_dict
from tests.cells import merges, with_force_limits

SETTINGS = settings(max_examples=12)


@SETTINGS
@given(merges())
def test_ball_joint_forces_obey_newton_euler_and_carry_no_internal_force(merge):
    """The ball-joint forces F - L (axis forces less each slider's own load) move the part as the plan does, and lie
    in the row space of W (minimum norm): no false internal force, whatever the slider masses."""
    model, initial, target = merge
    plan = plan_merge(model, MergeSpec(initial, target)).plan
    h = 1e-3
    times = np.linspace(0.2, plan.duration - 0.2, 9)
    now = plan.sample(times)
    joint = ball_joint_forces(model, now.axis_force, now.axis_acceleration)
    com = [plan.sample(times + k * h).com_position for k in (-1, 0, 1)]
    acceleration = (com[2] - 2 * com[1] + com[0]) / h**2
    # finite differences over 1 ms resolve ~0.02 N; the inertial part is tens of N, so a plan without it fails
    np.testing.assert_allclose(joint.sum(axis=1), model.part_mass * (acceleration - model.gravity), rtol=0, atol=0.1)
    for k, rotation in enumerate(now.rotation_matrix):
        internal = null_space_projector(structure_matrix(model, rotation)[0]) @ joint[k].reshape(12)
        assert np.abs(internal).max() < 1e-6


@settings(max_examples=4)
@given(merges(angle=0.2, stroke=2.0))
def test_large_rotations_plan_and_verify_on_random_cells(merge):
    """Tens of degrees between start and target (rotation vectors up to 0.35 rad apart), and through theta = 0 of
    the paper's ZXZ angles (the geodesic has no such singularity)."""
    model, initial, target = merge
    verified = plan_merge(model, MergeSpec(initial, target))
    assert verified.report.final_position_error < 1e-9 and verified.report.max_distance_error < 1e-9


def test_a_typo_in_the_axis_defaults_is_reported_there(config_path):
    data = yaml.safe_load(config_path.read_text())
    data["axis_defaults"]["x"]["v_mxa"] = 1.0
    with pytest.raises(ConfigError, match=r"axis_defaults\.x: unknown key\(s\) \['v_mxa'\]"):
        model_from_dict(data)


def test_an_inertia_no_rigid_body_has_is_refused(config_path):
    data = yaml.safe_load(config_path.read_text())
    data["part"]["inertia"] = [1000.0, 1000.0, 3000.0]
    with pytest.raises(ConfigError, match="triangle inequality"):
        model_from_dict(data)


@settings(max_examples=8)
@given(merges(angle=0.2, stroke=2.0), st.floats(1e-3, 20.0))
def test_force_limits_close_to_the_static_load_plan_verified_or_are_refused(merge, steps):
    """Force limits above the largest static load at the planner's force samples by `steps` times the largest
    change of that load between two samples: within one step, where the load between the samples may reach the
    limit (one step included), the merge is refused as INFEASIBLE_LIMITS before anything moves; beyond, it is planned and passes the
    1 kHz verification. Never a plan that fails verification, nor one that takes hours."""
    model, initial, target = merge
    static = force_terms(model, GeodesicPath(model, initial, target), np.linspace(0.0, 1.0, FORCE_GRID)).static
    step = np.abs(np.diff(static, axis=0)).max(axis=0)
    varying = step > 1e-3  # N; an axis whose static load does not change along the path keeps its limit
    assume(varying.any())
    limited = with_force_limits(
        model, np.where(varying, np.abs(static).max(axis=0) + steps * step, model.axis_limit("f_max"))
    )
    try:
        verified = plan_merge(limited, MergeSpec(initial, target))
    except PlanningError as error:
        assert steps <= 1.0 and error.code == ErrorCode.INFEASIBLE_LIMITS, error.message
        assert "reaches its force limit" in error.message
        return
    assert steps > 1.0
    assert np.all(np.abs(verified.report.points.axis_force) <= limited.axis_limit("f_max"))
