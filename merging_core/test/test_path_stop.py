import numpy as np
import pytest
import ruckig
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import cumulative_trapezoid

from merging_core.joint_trajectory import AxisState, ReceivedTrajectory, accept_trajectory
from merging_core.movement_authority import AUTHORITY_STEP_NS, authority_start_ns, shortest_lead
from merging_core.path_stop import (
    DESIGN_MARGIN,
    JOIN_SCALES,
    STOP_GRID_NS,
    STOP_LEAD,
    STOP_TIGHTENING,
    StopCommand,
    StoppingClock,
    StopRamp,
    design_stop,
    join_ramp,
    lowest_velocity,
    minimum_stop_time,
    ramp_peaks,
    ramp_start_ns,
    ruckig_ramp,
    trajectory_sampler,
    velocity_stop,
)
from merging_core.planner import MergeSpec, plan_merge
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from tests.cells import merges

JOINTS = ["x", "y", "z"]
START = 100.0  # s, the trajectories' common start on the test clock


def held_trajectories(verified) -> list:
    """The four positioners' trajectories of a verified plan, with the points the planner publishes, as the drivers
    accept them."""
    points = verified.report.points
    result = []
    for i in range(4):
        c = slice(3 * i, 3 * i + 3)
        rest = AxisState(points.axis_position[0, c], np.zeros(3), np.zeros(3))
        stroke = (np.full(3, -1.0), np.full(3, 1.0))
        result.append(
            accept_trajectory(
                ReceivedTrajectory(
                    JOINTS, START, list(points.time), points.axis_position[:, c].tolist(),
                    points.axis_velocity[:, c].tolist(), points.axis_acceleration[:, c].tolist(),
                ),
                JOINTS, stroke, START, rest,
            )
        )  # fmt: skip
    return result


@pytest.fixture(scope="module")
def trajectories():
    """A default-scenario plan and its trajectories."""
    model = load_model(default_model_path())
    initial = Pose.from_xyz_angles(np.array([20.0, -15.0, 10.0]) * 1e-3, np.radians([0.3, -0.2, 0.25]))
    verified = plan_merge(model, MergeSpec(initial, Pose.identity()))
    return model, verified.plan, held_trajectories(verified)


def stop_ramp_or_skip(*shape) -> StopRamp:
    """StopRamp(*shape), or the example skipped where the virtual axis cannot stop without moving back."""
    try:
        return StopRamp(*shape)
    except ValueError:
        assume(False)


def sampler(held):
    return trajectory_sampler(held)


def reference(trajectory, ramp, t):
    tau, kappa, kappa_dot, _ = ramp.clock(t)
    state = trajectory.sample(float(tau))
    return state.position, state.velocity * kappa, state.acceleration * kappa**2 + state.velocity * kappa_dot


@settings(max_examples=15)
@given(st.floats(0.3, 7.5))
def test_designed_stop_keeps_every_axis_within_the_e_stop_limits_and_the_part_rigid(trajectories, stop_after):
    model, _, held = trajectories
    a_stop, j_stop = model.axis_limit("a_stop"), model.axis_limit("j_stop")
    ramp = design_stop(START + stop_after, sampler(held), a_stop, j_stop)
    peak_a, peak_j = ramp_peaks(ramp, sampler(held), rate=20000.0)
    assert np.all(peak_a <= a_stop * (1 + 1e-6)) and np.all(peak_j <= j_stop * (1 + 1e-6))
    nominal = np.linalg.norm(model.ball_joints[:, None] - model.ball_joints[None], axis=-1)
    for t in np.linspace(ramp.start, ramp.end_time + 0.05, 30):
        joints = np.array([reference(tr, ramp, t)[0] for tr in held]) + model.axis_bases
        distances = np.linalg.norm(joints[:, None] - joints[None], axis=-1)
        assert np.abs(distances - nominal).max() < 1e-9
    final = [reference(tr, ramp, ramp.end_time) for tr in held]
    assert max(np.abs(v).max() for _, v, _ in final) < 1e-12


@settings(max_examples=15)
@given(st.floats(0.3, 7.5))
def test_designed_stop_is_close_to_the_shortest_any_axis_allows(trajectories, stop_after):
    """No stop can be shorter than the slowest single axis' own jerk-limited stop; the path-consistent one is within
    a few percent of it (the margin, and where the trajectory accelerates, the bisection)."""
    model, _, held = trajectories
    a_stop, j_stop = model.axis_limit("a_stop"), model.axis_limit("j_stop")
    start = START + stop_after
    ramp = design_stop(start, sampler(held), a_stop, j_stop)
    velocity, acceleration, _ = sampler(held)(np.array([start]))
    shortest = max(
        minimum_stop_time(v, a, sa, sj)
        for v, a, sa, sj in zip(velocity[0], acceleration[0], a_stop, j_stop, strict=True)
    )
    assert shortest <= ramp.duration * (1 + 1e-6)
    # At constant speed the ramp is the shortest; where the trajectory itself accelerates or brakes, the one-pass
    # conservative design is up to ~2.1 x that bound on the default plan (a time-optimal ramp along the path would
    # close it; see the README).
    cruising = np.abs(acceleration[0]).max() < 1e-9
    assert ramp.duration <= (1.0 + 2 * DESIGN_MARGIN if cruising else 2.2) * shortest + 0.003  # at rest: ~2 ms


@settings(max_examples=15)
@given(st.floats(0.3, 7.5))
def test_a_tightened_stop_stays_within_the_limits_and_is_never_longer(trajectories, stop_after):
    """A fault's stop (STOP_TIGHTENING steps) is checked like the one-pass design, and never longer; where the
    trajectory cruises both are within the margin of the bound, where it brakes the tightened one is shorter."""
    model, _, held = trajectories
    a_stop, j_stop = model.axis_limit("a_stop"), model.axis_limit("j_stop")
    start = START + stop_after
    one_pass = design_stop(start, sampler(held), a_stop, j_stop)
    ramp = design_stop(start, sampler(held), a_stop, j_stop, STOP_TIGHTENING)
    peak_a, peak_j = ramp_peaks(ramp, sampler(held), rate=20000.0)
    assert np.all(peak_a <= a_stop * (1 + 1e-6)) and np.all(peak_j <= j_stop * (1 + 1e-6))
    assert ramp.duration <= one_pass.duration * (1 + 1e-12)
    velocity, acceleration, _ = sampler(held)(np.array([start]))
    shortest = max(
        minimum_stop_time(v, a, sa, sj)
        for v, a, sa, sj in zip(velocity[0], acceleration[0], a_stop, j_stop, strict=True)
    )
    # measured on the default plan: <= 1.035 x the bound (where the trajectory's own acceleration changes over the
    # ramp: the jerk phases before and at the end of braking), against 1.76 x for the one-pass design
    if shortest > 0.0:  # (at rest there is nothing to compare)
        print(f"stop {ramp.duration:.4f} s = {ramp.duration / shortest:.4f} x the shortest any one axis allows")
    assert ramp.duration <= 1.05 * shortest + 0.003  # at rest: ~2 ms


@settings(max_examples=15)
@given(merges(), st.floats(0.02, 0.98))
def test_a_faults_stop_on_a_random_cell_is_within_the_limits_and_5_percent_of_the_bound(merge, fraction):
    """Random layouts, inertias, slider masses, nominal poses and targets, stopped anywhere: every axis within
    a_stop and j_stop at 20 kHz, the rigid-body path kept, and standstill within 1.05 x the shortest stop any one
    axis allows from its state (measured here: <= 1.036)."""
    model, initial, target = merge
    verified = plan_merge(model, MergeSpec(initial, target))
    held = held_trajectories(verified)
    a_stop, j_stop = model.axis_limit("a_stop"), model.axis_limit("j_stop")
    start = START + fraction * verified.plan.duration
    ramp = design_stop(start, sampler(held), a_stop, j_stop, STOP_TIGHTENING)
    peak_a, peak_j = ramp_peaks(ramp, sampler(held), rate=20000.0)
    assert np.all(peak_a <= a_stop * (1 + 1e-6)) and np.all(peak_j <= j_stop * (1 + 1e-6))
    velocity, acceleration, _ = sampler(held)(np.array([start]))
    shortest = max(
        minimum_stop_time(v, a, sa, sj)
        for v, a, sa, sj in zip(velocity[0], acceleration[0], a_stop, j_stop, strict=True)
    )
    if shortest > 0.0:  # (at rest there is nothing to compare)
        print(f"stop {ramp.duration:.4f} s = {ramp.duration / shortest:.4f} x the shortest any one axis allows")
    assert shortest <= ramp.duration * (1 + 1e-6) and ramp.duration <= 1.05 * shortest + 0.003  # at rest: ~2 ms
    final = sampler(held)(ramp.clock(np.array([ramp.end_time]))[0])[0] * ramp.clock(ramp.end_time)[1]
    assert np.abs(final).max() < 1e-12


@settings(max_examples=40)
@given(st.floats(1.0, 20.0), st.floats(20.0, 500.0), st.floats(-0.8, 1.0))
def test_a_ramp_with_trajectory_acceleration_stops_its_virtual_axis_as_fast_as_it_can(deceleration, jerk, share):
    """The virtual axis p(u) = u + c u^2 / 2 on the ramp's clock makes exactly the shortest stop from (1, c) within
    the ramp's limits (c = share x deceleration); the clock is continuous, its derivatives are its rates, and it
    ends at rest at its standstill."""
    c = share * deceleration
    ramp = stop_ramp_or_skip(10.0, deceleration, jerk, c)
    t = np.linspace(ramp.start - 0.01, ramp.end_time + 0.01, 40001)
    tau, kappa, kappa_dot, kappa_ddot = ramp.clock(t)
    u = tau - ramp.start
    virtual_speed = np.where(t < ramp.start, 1.0 + c * u, (1.0 + c * u) * kappa)
    reference = velocity_stop((1.0, c), (deceleration, jerk)).evaluate(t - ramp.start)[1]
    np.testing.assert_allclose(virtual_speed[t >= ramp.start], reference[t >= ramp.start], atol=1e-9)
    assert kappa[-1] == pytest.approx(0.0, abs=1e-9) and tau[-1] == pytest.approx(ramp.standstill, abs=1e-12)
    # each rate is the derivative of the one before: integrated, it gives it back (across the jerk steps too)
    for value, rate in ((tau, kappa), (kappa, kappa_dot), (kappa_dot, kappa_ddot)):
        integrated = value[0] + cumulative_trapezoid(rate, t, initial=0.0)
        # the trapezoid's error: up to half a step's change at each of the (at most 9) jumps of kappa_ddot
        assert np.abs(integrated - value).max() <= 10.0 * (t[1] - t[0]) * np.abs(rate).max() + 1e-9
    assert np.all(kappa >= -1e-12)


def test_ramp_is_continuous_and_ends_at_its_standstill():
    ramp = StopRamp(10.0, 5.0, 100.0)
    t = np.linspace(9.9, ramp.end_time + 0.1, 20001)
    tau, kappa, kappa_dot, kappa_ddot = ramp.clock(t)
    assert kappa[0] == 1.0 and kappa[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.abs(np.diff(kappa)).max() < 5.0 * (t[1] - t[0]) * 1.001
    assert np.abs(kappa_dot).max() <= 5.0 * (1 + 1e-12) and np.abs(kappa_ddot).max() <= 100.0
    np.testing.assert_allclose(tau[-1], ramp.standstill, atol=1e-12)
    np.testing.assert_allclose(np.gradient(tau, t), kappa, atol=1e-3)


@settings(max_examples=30)
@given(st.floats(0.0, 0.02), st.floats(1.0, 20.0), st.floats(20.0, 500.0), st.floats(-0.4, 0.4))
def test_a_late_driver_joins_without_a_jump_and_stands_still_at_the_same_point(lateness, deceleration, jerk, share):
    ramp = stop_ramp_or_skip(10.0, deceleration, jerk, share * deceleration)
    now = ramp.start + lateness
    joined = join_ramp(now, (now, 1.0, 0.0), ramp)
    tau, kappa, kappa_dot, _ = joined.clock(np.array([now, joined.end_time]))
    assert tau[0] == pytest.approx(now, abs=1e-12) and kappa[0] == pytest.approx(1.0, abs=1e-12)
    assert kappa_dot[0] == pytest.approx(0.0, abs=1e-9)
    assert tau[1] == pytest.approx(ramp.standstill, abs=1e-9) and kappa[1] == pytest.approx(0.0, abs=1e-9)
    t = np.linspace(now, joined.end_time, 2001)
    assert np.all(joined.clock(t)[1] >= -1e-12)  # never backwards along the path
    # the gentlest join of the ladder: 2 % softer limits cannot reach the standstill without going backwards
    peak_rate_change, peak_rate_jerk = ramp.peak_rates
    scale = np.abs(joined.clock(t)[2]).max() / peak_rate_change
    if scale > JOIN_SCALES[0] * 1.02:
        softer = (peak_rate_change * scale / 1.02, peak_rate_jerk * scale / 1.02)
        with pytest.raises(ruckig.RuckigError):
            ruckig_ramp(now, (now, 1.0, 0.0), ramp.standstill, softer)


def test_the_earliest_standstill_wins_whoever_heard_it_first():
    early, late = StopRamp(10.0, 5.0, 100.0), StopRamp(10.004, 5.0, 100.0)
    first, second = StoppingClock(), StoppingClock()
    assert first.adopt(StopCommand(early, "a", "x"), 9.995) and not first.adopt(StopCommand(late, "b", "y"), 9.999)
    assert second.adopt(StopCommand(late, "b", "y"), 9.995) and second.adopt(StopCommand(early, "a", "x"), 10.002)
    for clock in (first, second):
        assert clock.state(11.0)[0] == pytest.approx(early.standstill, abs=1e-9)
        assert clock.stopped(11.0) and clock.command.origin == "a"


@given(st.integers(0, 10**12), st.integers(0, 9_999_999))
def test_stops_detected_within_one_grid_interval_begin_together(detection_ns, later):
    """Drivers that detect independently within one grid interval of the ramp starts design the same ramp."""
    start = ramp_start_ns(detection_ns)
    assert (
        start % STOP_GRID_NS == 0
        and detection_ns + STOP_LEAD * 1e9 <= start < detection_ns + STOP_LEAD * 1e9 + STOP_GRID_NS
    )
    if ramp_start_ns(detection_ns + later) != start:
        assert ramp_start_ns(detection_ns + later) == start + STOP_GRID_NS


def test_authority_extends_while_following_and_its_ramp_is_the_standstill_without_more():
    """A clock under authority runs at rate 1 until the authority's ramp; extensions move it later until it has
    begun; a stop replaces it, exactly when heard before either ramp begins."""
    clock = StoppingClock()
    first, later = StopRamp(10.0, 5.0, 100.0), StopRamp(10.05, 5.0, 100.0)
    assert clock.extend(first, 9.7) and clock.state(9.99) == (9.99, 1.0, 0.0)
    assert not clock.extend(StopRamp(9.95, 5.0, 100.0), 9.75)  # never earlier
    assert clock.extend(later, 9.76) and clock.ramp is later
    assert clock.stopped(later.end_time) and clock.state(later.end_time + 1.0)[0] == pytest.approx(later.standstill)
    assert not clock.extend(StopRamp(10.1, 5.0, 100.0), 10.06)  # its ramp has begun: the drive finishes it
    stop = StopRamp(9.9, 5.0, 100.0)
    fresh = StoppingClock()
    fresh.extend(first, 9.7)
    assert fresh.adopt(StopCommand(stop, "a", "x"), 9.8) and fresh.ramp is stop
    assert not fresh.extend(later, 9.81)  # a stop is never undone by authority
    braking = StoppingClock()
    braking.extend(first, 9.7)
    assert braking.adopt(StopCommand(StopRamp(10.02, 5.0, 100.0), "a", "x"), 10.01)  # joins from its own ramp
    assert braking.ramp.standstill == pytest.approx(StopRamp(10.02, 5.0, 100.0).standstill, abs=1e-9)
    assert braking.state(10.01)[1] == pytest.approx(first.clock(10.01)[1], abs=1e-12)


@given(st.integers(0, 10**12), st.floats(0.15, 2.0))
def test_authority_ends_on_the_common_grid_within_its_lead(now_ns, lead):
    start = authority_start_ns(now_ns, lead)
    assert start % AUTHORITY_STEP_NS == 0
    assert now_ns + shortest_lead(lead) * 1e9 - 1 < start <= now_ns + lead * 1e9 + 1


def test_an_authority_that_ran_out_before_the_motion_start_is_renewed():
    """A driver held off past its authority before its trajectory starts: the clock stood still before the start,
    where the reference holds, so a new authority is taken; after the start it is not."""
    clock = StoppingClock()
    assert clock.extend(StopRamp(9.5, 5.0, 100.0), 9.2, motion_start=10.0)
    assert clock.stopped(9.8)
    assert clock.extend(StopRamp(10.2, 5.0, 100.0), 9.9, motion_start=10.0)
    assert clock.state(10.1) == (10.1, 1.0, 0.0)
    late = StoppingClock()
    late.extend(StopRamp(10.3, 5.0, 100.0), 10.0, motion_start=10.0)
    assert not late.extend(StopRamp(10.6, 5.0, 100.0), 10.4, motion_start=10.0)


@settings(max_examples=40)
@given(st.floats(1e-4, 2.0), st.floats(0.01, 20.0), st.floats(0.1, 500.0))
def test_the_closed_form_stop_from_constant_speed_is_ruckigs(velocity, deceleration, jerk):
    """velocity_stop from (v, 0): the closed form (jerk -J, 0, +J) takes ruckig's time and ends at rest."""
    phases = velocity_stop((velocity, 0.0), (deceleration, jerk))
    parameters = ruckig.InputParameter(1)
    parameters.control_interface = ruckig.ControlInterface.Velocity
    parameters.current_velocity, parameters.target_velocity = [velocity], [0.0]
    parameters.max_velocity, parameters.max_acceleration, parameters.max_jerk = [velocity + 1.0], [deceleration], [jerk]
    trajectory = ruckig.Trajectory(1)
    ruckig.Ruckig(1).calculate(parameters, trajectory)
    assert phases.duration == pytest.approx(trajectory.duration, rel=1e-9)
    _, final_velocity, final_acceleration, _ = phases.evaluate(np.array([phases.duration]))
    assert abs(final_velocity[0]) < 1e-12 * max(1.0, velocity) and abs(final_acceleration[0]) < 1e-9 * deceleration


def test_a_ramp_whose_virtual_axis_would_move_back_is_refused():
    """From (1, -7) a jerk of 20 cannot bring the deceleration back to 0 before the speed passes 0: no such ramp."""
    assert lowest_velocity(velocity_stop((1.0, -7.0), (14.0, 20.0))) < -0.1
    with pytest.raises(ValueError, match="moves back"):
        StopRamp(10.0, 14.0, 20.0, -7.0)
