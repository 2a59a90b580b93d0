import dataclasses

import numpy as np
import pytest
import ruckig
from hypothesis import given, settings
from hypothesis import strategies as st

from merging_core.errors import ErrorCode, PlanningError
from merging_core.geodesic_path import GeodesicPath
from merging_core.kinematics import forward_kinematics
from merging_core.plan import Plan, PlanSegment
from merging_core.planner import MergeSpec, plan_merge
from merging_core.pose import Pose
from merging_core.shortest_scaling import bisect_quintic_duration, closed_form_quintic_duration, quintic_bounds
from merging_core.system_model import model_from_dict
from merging_core.time_scaling import MIN_PHASE, QuinticScaling, SCurveScaling
from merging_core.verification import verify_plan

offsets = st.tuples(st.floats(0.001, 0.03), st.floats(-0.03, 0.03), st.floats(-0.03, 0.03))
angles = st.tuples(*[st.floats(-0.008, 0.008)] * 3)


@settings(max_examples=30)
@given(st.floats(0.1, 100.0))
def test_quintic_boundary_conditions(duration):
    scaling = QuinticScaling(duration)
    s, sd, sdd, _ = scaling.evaluate(np.array([0.0, duration]))
    np.testing.assert_allclose(s, [0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(sd, 0.0, atol=1e-15)
    np.testing.assert_allclose(sdd, 0.0, atol=1e-15)
    _, u1, u2, u3 = QuinticScaling.unit(np.linspace(0, 1, 100001))
    assert abs(u1.max() - QuinticScaling.PEAK_FIRST) < 1e-9
    assert abs(np.abs(u2).max() - QuinticScaling.PEAK_SECOND) < 1e-6
    assert abs(np.abs(u3).max() - QuinticScaling.PEAK_THIRD) < 1e-9


@settings(max_examples=40)
@given(st.floats(0.01, 5.0), st.floats(0.01, 5.0), st.floats(0.01, 50.0))
def test_s_curve_is_time_optimal_like_ruckig(v, a, j):
    scaling = SCurveScaling(v, a, j)
    otg = ruckig.Ruckig(1)
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.target_position = [0.0], [1.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
    trajectory = ruckig.Trajectory(1)
    otg.calculate(inp, trajectory)
    # time-optimal, but for a constant-acceleration phase shorter than MIN_PHASE, removed by a lower jerk
    assert trajectory.duration * (1 - 1e-9) <= scaling.duration <= trajectory.duration + MIN_PHASE
    t = np.linspace(0.0, scaling.duration, 20001)
    s, sd, sdd, sddd = scaling.evaluate(t)
    assert s[-1] == 1.0 and 0.0 <= 1.0 - s[-2] <= v * (t[1] - t[0])
    assert sd.max() <= v * (1 + 1e-12) and np.abs(sdd).max() <= a * (1 + 1e-12) and np.abs(sddd).max() <= j
    assert np.all(np.diff(s) >= -1e-15)
    reference = np.array([trajectory.at_time(float(x))[0][0] for x in t[::500]])
    # where the lower jerk removed a short phase, the profiles part by up to v x the difference of their durations
    np.testing.assert_allclose(s[::500], reference, atol=1e-6 + v * max(0.0, scaling.duration - trajectory.duration))


def test_closed_form_quintic_duration_equals_bisection(model, small_correction, large_correction):
    for initial in (small_correction, large_correction):
        bounds = quintic_bounds(model, GeodesicPath(model, initial, Pose.identity()))
        closed = closed_form_quintic_duration(model, bounds)
        assert bisect_quintic_duration(model, bounds) == pytest.approx(closed, rel=1e-6)


@settings(max_examples=12)
@given(offsets, angles, st.sampled_from(["quintic", "time_optimal"]))
def test_shared_time_scaling_keeps_the_part_rigid(model, offset, angle, profile):
    initial = Pose.from_xyz_angles(offset, angle)
    verified = plan_merge(model, MergeSpec(initial, Pose.identity(), profile))
    samples = verified.plan.sample(verified.plan.sample_times(1000.0))
    rng = np.random.default_rng(0)
    for k in rng.integers(0, len(samples.time), 20):
        result = forward_kinematics(model, samples.axis_position[k])
        assert result.residual_rms < 1e-12
        position_error, angle_error = result.pose.distance_to(Pose(samples.com_position[k], samples.rotation[k]))
        assert position_error < 1e-12 and angle_error < 1e-12
    assert verified.report.max_distance_error < 1e-12


def test_analytic_axis_derivatives_match_finite_differences(model, large_correction):
    plan = plan_merge(model, MergeSpec(large_correction, Pose.identity(), "time_optimal")).plan
    t = np.linspace(0.3, plan.duration - 0.3, 9)
    h = 1e-4
    before, now, after = (plan.sample(t + k * h) for k in (-1, 0, 1))
    np.testing.assert_allclose(now.axis_velocity, (after.axis_position - before.axis_position) / (2 * h), atol=1e-9)
    np.testing.assert_allclose(now.axis_acceleration, (after.axis_velocity - before.axis_velocity) / (2 * h), atol=1e-7)


@pytest.mark.parametrize("profile", ["time_optimal", "quintic"])
def test_jerk_matches_finite_differences_of_the_acceleration(model, large_correction, profile):
    """Midway between the knots (every jerk switch is one), where the S-curve's jerk is smooth."""
    plan = plan_merge(model, MergeSpec(large_correction, Pose.identity(), profile)).plan
    knots = plan.knot_times(0.1)
    t = 0.5 * (knots[1:] + knots[:-1])
    h = 1e-5
    before, now, after = (plan.sample(t + k * h) for k in (-1, 0, 1))
    differences = (after.axis_acceleration - before.axis_acceleration) / (2 * h)
    peak = np.abs(now.axis_jerk).max()
    assert peak > 1e-3  # m/s^3: not trivially zero
    np.testing.assert_allclose(now.axis_jerk, differences, rtol=0, atol=1e-6 * peak)


def test_default_scenario_regression(model, small_correction, large_correction):
    """Durations of the default scenario (s); a change here is a change of behaviour."""
    expected = {
        (0, "quintic"): 6.2915,
        (0, "time_optimal"): 4.5598,
        (1, "quintic"): 14.4708,
        (1, "time_optimal"): 8.9337,
    }
    for (case, profile), duration in expected.items():
        initial = (small_correction, large_correction)[case]
        verified = plan_merge(model, MergeSpec(initial, Pose.identity(), profile))
        assert verified.plan.duration == pytest.approx(duration, abs=2e-4), (case, profile)
        peaks = verified.report.peaks
        assert peaks.velocity.max() == pytest.approx(0.01, rel=1e-3)  # the velocity limit binds
        np.testing.assert_allclose(peaks.force[2::3], 13240.0, rtol=0.02)  # z axes carry weight + ram, shifted by tilt
    fast = plan_merge(model, MergeSpec(large_correction, Pose.identity(), "time_optimal")).plan.duration
    slow = plan_merge(model, MergeSpec(large_correction, Pose.identity(), "quintic")).plan.duration
    assert fast <= 0.65 * slow


def test_docking_phase_is_straight_and_at_creep_speed(model, small_correction):
    spec = MergeSpec(
        small_correction,
        Pose.identity(),
        "time_optimal",
        standoff_distance=0.01,
        docking_axis=np.array([0.0, 2.0, 0.0]),
        creep_speed=0.002,
    )
    verified = plan_merge(model, spec)
    plan = verified.plan
    assert [segment.phase for segment in plan.segments] == ["align", "dock"]
    np.testing.assert_allclose(verified.standoff_pose.position, [0.0, -0.01, 0.0], atol=1e-15)
    samples = verified.plan.sample(verified.plan.sample_times(1000.0))
    docking = samples.segment == 1
    velocity = samples.axis_velocity[docking].reshape(-1, 4, 3)
    np.testing.assert_allclose(velocity[:, :, [0, 2]], 0.0, atol=1e-15)
    assert velocity[:, :, 1].max() == pytest.approx(0.002, rel=1e-9)
    boundary = np.searchsorted(samples.time, plan.segments[1].start_time)
    np.testing.assert_allclose(samples.axis_velocity[boundary], 0.0, atol=1e-12)


def test_requested_duration_is_honoured_or_refused(model, small_correction):
    for profile in ("quintic", "time_optimal"):
        shortest = plan_merge(model, MergeSpec(small_correction, Pose.identity(), profile)).plan.duration
        slow = plan_merge(model, MergeSpec(small_correction, Pose.identity(), profile, duration=2 * shortest))
        assert slow.plan.duration == pytest.approx(2 * shortest, rel=1e-12)
        with pytest.raises(PlanningError, match="shorter than the") as error:
            plan_merge(model, MergeSpec(small_correction, Pose.identity(), profile, duration=0.5 * shortest))
        assert error.value.code == ErrorCode.INVALID_DURATION


@pytest.mark.parametrize(
    "spec_kwargs, code, text",
    [
        ({"profile": "bang_bang"}, ErrorCode.UNKNOWN_PROFILE, "bang_bang"),
        ({"duration": -1.0}, ErrorCode.INVALID_DURATION, "-1.0"),
        ({"duration": float("nan")}, ErrorCode.INVALID_DURATION, "nan"),
        ({"target": Pose(np.array([0.2, 0.0, 0.0]), Pose.identity().rotation)}, ErrorCode.OUT_OF_STROKE, "150.000 mm"),
        ({"standoff_distance": -0.01}, ErrorCode.INVALID_DOCKING, "-0.01"),
        ({"standoff_distance": 0.01, "creep_speed": 0.0}, ErrorCode.INVALID_DOCKING, "creep speed"),
        (
            {"standoff_distance": 0.01, "creep_speed": 0.001, "docking_axis": np.zeros(3)},
            ErrorCode.INVALID_DOCKING,
            "axis",
        ),
        ({"initial": Pose.identity()}, ErrorCode.INVALID_POSE, "coincide"),
    ],
)
def test_bad_requests_are_refused(model, small_correction, spec_kwargs, code, text):
    spec = MergeSpec(**{"initial": small_correction, "target": Pose.identity(), **spec_kwargs})
    with pytest.raises(PlanningError) as error:
        plan_merge(model, spec)
    assert error.value.code == code and text in error.value.message


def test_bad_poses_are_refused():
    for position, quaternion, text in (
        ([np.nan, 0, 0], [0, 0, 0, 1], "finite"),
        ([0, 0, 0], [0, 0, 0, 0], "unit quaternion"),
        ([0, 0, 0], [0, 0, 0, 1.1], "|q| = 1.1"),
    ):
        with pytest.raises(PlanningError, match=None) as error:
            Pose.from_position_quaternion(position, quaternion, "target_pose")
        assert error.value.code == ErrorCode.INVALID_POSE and text in error.value.message


def test_force_limit_below_static_load_is_infeasible(config_path, small_correction):
    import yaml

    data = yaml.safe_load(config_path.read_text())
    data["axis_defaults"]["z"]["f_max"] = 12000.0
    model = model_from_dict(data)
    with pytest.raises(
        PlanningError, match=r"positioner_\d_z: static load 13\d\d\d.\d N reaches its force limit 12000.0 N"
    ) as error:
        plan_merge(model, MergeSpec(small_correction, Pose.identity(), "time_optimal"))
    assert error.value.code == ErrorCode.INFEASIBLE_LIMITS


def test_verification_names_axis_limit_time_and_amount(model, small_correction):
    path = GeodesicPath(model, small_correction, Pose.identity())
    too_fast = Plan(model, "quintic", (PlanSegment("align", path, QuinticScaling(2.0), 0.0),))
    with pytest.raises(PlanningError) as error:
        verify_plan(too_fast)
    assert error.value.code == ErrorCode.VERIFICATION_FAILED
    message = error.value.message
    assert "positioner_" in message and "exceeds the limit" in message and "at t = " in message and "by " in message


def with_axis_limits(model, **fields):
    """model with the given AxisLimits fields replaced by 12-vectors (joint_names order)."""
    positioners = tuple(
        dataclasses.replace(
            p,
            axes=tuple(
                dataclasses.replace(a, **{name: float(values[3 * i + k]) for name, values in fields.items()})
                for k, a in enumerate(p.axes)
            ),
        )
        for i, p in enumerate(model.positioners)
    )
    return dataclasses.replace(model, positioners=positioners)


@pytest.mark.parametrize(
    "limit, peak, text",
    [
        ("v_max", "velocity", "|velocity|"),
        ("a_max", "acceleration", "|acceleration|"),
        ("j_max", "jerk", "|jerk|"),
        ("f_max", "force", "|force|"),
        ("stroke_max", "max_position", "above the stroke limit"),
    ],
)
def test_every_limit_of_the_verification_can_fail_it(model, small_correction, limit, peak, text):
    """The verified plan re-verified on the cell with one limit just below what the plan reaches fails it."""
    verified = plan_merge(model, MergeSpec(small_correction, Pose.identity()))
    reached = getattr(verified.report.peaks, peak)
    tightened = model.axis_limit(limit).copy()
    worst = int(np.argmax(np.abs(reached)))
    tightened[worst] = abs(reached[worst]) * (1.0 - 1e-3)
    plan = verified.plan
    with pytest.raises(PlanningError) as error:
        verify_plan(Plan(with_axis_limits(model, **{limit: tightened}), plan.profile, plan.segments))
    assert error.value.code == ErrorCode.VERIFICATION_FAILED and text in error.value.message
    assert model.joint_names[worst] in error.value.message


def test_a_plan_for_another_cell_fails_the_final_pose_check(model, small_correction):
    plan = plan_merge(model, MergeSpec(small_correction, Pose.identity())).plan
    moved = dataclasses.replace(
        model.positioners[0], ball_joint=model.positioners[0].ball_joint + np.array([0.0, 0.0, 1e-3])
    )
    other = dataclasses.replace(model, positioners=(moved, *model.positioners[1:]))
    with pytest.raises(PlanningError) as error:
        verify_plan(Plan(other, plan.profile, plan.segments))
    assert error.value.code == ErrorCode.VERIFICATION_FAILED
    assert "final pose misses the target" in error.value.message or "change distance" in error.value.message
