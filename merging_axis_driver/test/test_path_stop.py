import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from merging_axis_driver.faults import parse_fault
from merging_axis_driver.joint_trajectory import AxisState, accept_trajectory
from merging_axis_driver.path_stop import PathStop
from merging_axis_driver.supervision import SupervisionLimits, detect_fault
from merging_planner_node.planning.planner import MergeSpec, plan_merge
from merging_planner_node.planning.pose import Pose
from merging_planner_node.planning.system_model import default_model_path, load_model

JOINTS = ["x", "y", "z"]


@pytest.fixture(scope="module")
def trajectories():
    """The four positioners' trajectories of a default-scenario plan, as the drivers hold them."""
    model = load_model(default_model_path())
    initial = Pose.from_xyz_angles(np.array([20.0, -15.0, 10.0]) * 1e-3, np.radians([0.3, -0.2, 0.25]))
    plan = plan_merge(model, MergeSpec(initial, Pose.identity())).plan
    times = plan.sample_times(10.0)
    samples = plan.sample(times)
    result = []
    for i in range(4):
        c = slice(3 * i, 3 * i + 3)
        rest = AxisState(samples.axis_position[0, c], np.zeros(3), np.zeros(3))
        stroke = (np.full(3, -1.0), np.full(3, 1.0))
        result.append(
            accept_trajectory(
                JOINTS, JOINTS, 100.0, list(times), samples.axis_position[:, c].tolist(),
                samples.axis_velocity[:, c].tolist(), samples.axis_acceleration[:, c].tolist(), 100.0, rest, stroke,
            )
        )  # fmt: skip
    return model, plan, result


@settings(max_examples=25, deadline=None)
@given(st.floats(0.5, 4.0), st.floats(0.03, 0.2))
def test_stop_keeps_the_part_rigid_and_stands_still(trajectories, stop_after, duration):
    model, _, held = trajectories
    stop = PathStop(100.0 + stop_after, duration)
    nominal = np.linalg.norm(model.ball_joints[:, None] - model.ball_joints[None], axis=-1)
    for t in np.linspace(stop.start, stop.start + duration * 1.2, 40):
        states = [stop.sample(trajectory, t) for trajectory in held]
        joints = np.array([s.position for s in states]) + model.axis_bases
        distances = np.linalg.norm(joints[:, None] - joints[None], axis=-1)
        assert np.abs(distances - nominal).max() < 1e-6  # quintic interpolation between 0.1 s points
    final = [stop.sample(trajectory, stop.start + duration) for trajectory in held]
    assert max(np.abs(s.velocity).max() for s in final) < 1e-12
    assert stop.stopped(stop.start + duration)


def test_stop_is_continuous_in_velocity_and_bounded_in_deceleration(trajectories):
    _, _, held = trajectories
    trajectory, stop = held[2], PathStop(102.0, 0.08)
    before = trajectory.sample(stop.start)
    at = stop.sample(trajectory, stop.start + 1e-9)
    np.testing.assert_allclose(at.velocity, before.velocity, atol=1e-9)
    decelerations = [np.abs(stop.sample(trajectory, t).acceleration).max() for t in np.linspace(102.0, 102.08, 81)]
    peak_velocity = np.abs(before.velocity).max()
    assert max(decelerations) <= 1.5 * peak_velocity / 0.08 * 1.05 + 0.01


LIMITS = SupervisionLimits(path_tolerance=2e-4, heartbeat_timeout=0.05, force_limits=np.array([5e3, 5e3, 3e4]))


@pytest.mark.parametrize(
    "kwargs, text",
    [
        (
            {"following_error": np.array([0.0, 3e-4, 0.0])},
            "y: following error 0.300 mm exceeds the path tolerance 0.200",
        ),
        ({"peer_silence": {"positioner_2": 0.1}}, "heartbeat of positioner_2 missing for 100 ms (timeout 50 ms)"),
        ({"force_feed_silence": 0.1}, "ball-joint force feed missing for 100 ms"),
        ({"axis_force": np.array([6000.0, 0.0, 13000.0])}, "x: axis force 6000 N exceeds its limit 5000 N"),
        ({"planned_force": np.array([0.0, 0.0, 11000.0])}, "z: axis force 13000 N departs from the planned 11000 N"),
    ],
)
def test_each_fault_is_detected_with_value_and_limit(kwargs, text):
    arguments = {
        "following_error": np.zeros(3),
        "axis_force": np.array([0.0, 0.0, 13000.0]),
        "peer_silence": {"positioner_2": 0.01},
        "force_feed_silence": 0.01,
        "planned_force": np.array([0.0, 0.0, 13000.0]),
        **kwargs,
    }
    reason = detect_fault(LIMITS, JOINTS, **arguments)
    assert reason is not None and text in reason


def test_healthy_state_is_not_a_fault():
    assert detect_fault(LIMITS, JOINTS, np.full(3, 1e-5), np.array([10.0, 0.0, 13e3]), {"p": 0.049}, 0.049) is None


def test_fault_specifications():
    fault = parse_fault("stall:z@4s")
    assert (fault.kind, fault.axis, fault.time) == ("stall", 2, 4.0)
    assert parse_fault("") is None
    with pytest.raises(ValueError, match="explode:z@1"):
        parse_fault("explode:z@1")
