"""Properties of planning on random cells (tests/cells.py): no symmetry of the shipped cell to hide a bug."""

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from merging_planner_node.planning.dynamics import ball_joint_forces, null_space_projector, structure_matrix
from merging_planner_node.planning.kinematics import inverse_kinematics
from merging_planner_node.planning.planner import MergeSpec, plan_merge
from merging_planner_node.planning.system_model import ConfigError, model_from_dict
from merging_planner_node.planning.trajectory_interpolation import sample_points
from merging_planner_node.ros_conversions import duration_msg
from tests.cells import cells, poses_near

SETTINGS = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def merges(draw, angle: float = 0.01, stroke: float = 0.3):
    model = draw(cells(stroke=stroke))
    initial, target = draw(poses_near(model, angle=angle)), draw(poses_near(model, angle=angle))
    assume(np.linalg.norm(initial.position - target.position) > 1e-3)  # something to move
    return model, initial, target


def published_times(times: np.ndarray) -> np.ndarray:
    """The point times as a driver reads them from builtin_interfaces/Duration."""
    return np.array([(lambda d: d.sec + d.nanosec * 1e-9)(duration_msg(float(t))) for t in times])


@SETTINGS
@given(merges(), st.sampled_from(["time_optimal", "quintic"]))
def test_the_published_points_as_a_driver_interpolates_them_stay_within_the_limits(merge, profile):
    model, initial, target = merge
    verified = plan_merge(model, MergeSpec(initial, target, profile))
    points = verified.report.points
    t = np.linspace(0.0, verified.plan.duration, max(2001, int(verified.plan.duration * 5000)))
    q, v, a, j = sample_points(
        published_times(points.time), points.axis_position, points.axis_velocity, points.axis_acceleration, t
    )
    for values, limit in ((v, "v_max"), (a, "a_max"), (j, "j_max")):
        assert np.all(np.abs(values) <= model.axis_limit(limit) * (1 + 1e-9)), limit
    np.testing.assert_allclose(q[-1], inverse_kinematics(model, target), atol=1e-9)
    assert verified.report.reference.startswith("the executed reference")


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


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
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
