"""DriveCommand and PathStop on the wire: a grant sent is the grant heard, to the ns, on any epoch; a stop request
carries no ramp."""

from hypothesis import given
from hypothesis import strategies as st

from merging_core.common_clock import clock_epoch_ns
from merging_core.movement_authority import AuthorityGrant
from merging_core.path_stop import StopRamp
from merging_interfaces.msg import PathStop
from merging_ros.conversions import time_msg
from merging_ros.trajectory_messages import drive_command, drive_state, heard_command, stop_command

NOW_NS = st.integers(1_700_000_000 * 10**9, 2_000_000_000 * 10**9)


@given(NOW_NS, st.integers(0, 10**12), st.integers(0, 10**12), st.floats(0.5, 20.0), st.floats(10.0, 500.0),
       st.booleans())  # fmt: skip
def test_a_grant_sent_is_the_grant_heard(now_ns, start_offset_ns, ramp_offset_ns, deceleration, jerk, stopping):
    epoch_ns = clock_epoch_ns(now_ns)
    start, ramp_start = (now_ns - epoch_ns + start_offset_ns) * 1e-9, (now_ns - epoch_ns + ramp_offset_ns) * 1e-9
    grant = AuthorityGrant(
        start, StopRamp(ramp_start, deceleration, jerk), stopping, "/positioner_1/axis_driver", "why"
    )
    heard = heard_command(drive_command(grant, 7, now_ns, epoch_ns), epoch_ns)
    assert heard.stamp == (now_ns - epoch_ns) * 1e-9
    received = heard.grant()
    assert abs(received.trajectory_start - start) < 1e-9 and abs(received.ramp.start - ramp_start) < 1e-9
    assert (received.ramp.deceleration, received.ramp.jerk, received.stopping) == (deceleration, jerk, stopping)
    assert (received.origin, received.reason) == ("/positioner_1/axis_driver", "why")


def test_a_stop_request_carries_no_ramp_and_a_stop_its_own():
    request = stop_command(PathStop(origin="panel", reason="operator stop"))
    assert request.ramp is None and (request.origin, request.reason) == ("panel", "operator stop")
    msg = PathStop(origin="/positioner_2/axis_driver", reason="following error", path_deceleration=4.0, path_jerk=80.0)
    msg.header.stamp = time_msg(1_800_000_012_500_000_000)
    stop = stop_command(msg, 1_800_000_000 * 10**9)
    assert stop.ramp.start == 12.5 and stop.ramp.deceleration == 4.0 and stop.ramp.jerk == 80.0


def test_a_drive_state_carries_demand_actual_force_and_the_following_error():
    demand = ([0.1, 0.2, 0.3], [0.01, 0.0, -0.01], [0.0, 0.001, 0.0])
    joints = ["positioner_1_x", "positioner_1_y", "positioner_1_z"]
    simulated = drive_state(
        joints,
        1_800_000_000_250_000_000,
        demand,
        ([0.1, 0.2, 0.2999], [0.01, 0.0, -0.011], [0.0, 0.0, 0.0]),
        [1.0, 2.0, 3.0],
    )
    assert simulated.joint_names == joints and simulated.header.stamp.nanosec == 250_000_000
    assert list(simulated.reference.positions) == list(simulated.output.positions) == demand[0]
    assert list(simulated.feedback.effort) == [1.0, 2.0, 3.0]
    assert abs(simulated.error.positions[2] - 1e-4) < 1e-12 and abs(simulated.error.velocities[2] - 1e-3) < 1e-12
    assert len(simulated.error.accelerations) == 3
    measured = drive_state(joints, 0, demand, ([0.1, 0.2, 0.3], [0.01, 0.0, -0.01]), [0.0, 0.0, 0.0])
    assert len(measured.feedback.accelerations) == 0 and len(measured.error.accelerations) == 0  # none measured
