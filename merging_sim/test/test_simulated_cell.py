"""The simulated cell executing planned merges on random cells (unequal slider masses, asymmetric layouts, full
inertia tensors, rotated nominal poses): Newton holds for the published forces, and synchronous drives move the
part rigidly along the plan with next to no internal force."""

import numpy as np
from hypothesis import given, settings

from merging_core.dynamics import axis_forces
from merging_core.movement_authority import AuthorityGrant
from merging_core.path_stop import StopRamp
from merging_core.planner import MergeSpec, plan_merge
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_sim.simulated_cell import SimulatedCell
from tests.cells import accepted_trajectories, merges

START = 1.0  # s
PERIOD = 0.01  # s, the node's publishing interval


def execute(model, initial, target, tail: float = 0.5):
    """Plan, load the four trajectories into the cell's drives with authority beyond their end, and run it in
    PERIOD intervals; per interval: its end s, mean ball-joint forces (4, 3) N, the part's CoM velocity m/s at
    the end, the internal forces (12,) N, the axis forces (4, 3) N, the pose; and the plan."""
    verified = plan_merge(model, MergeSpec(initial, target))
    cell = SimulatedCell(model, initial, stiffness=1e7, damping_ratio=0.7, bandwidth=100.0)
    for drive, trajectory in zip(cell.drives, accepted_trajectories(model, verified, START), strict=True):
        drive.load(trajectory)
        drive.grant(AuthorityGrant(START, StopRamp(START + verified.plan.duration + 10.0, 5.0, 100.0), False), 0.0)
    rows = []
    cell.start(START - 0.1)
    for k in range(1, int((verified.plan.duration + tail + 0.1) / PERIOD)):
        sample = cell.advance(START - 0.1 + k * PERIOD)
        t = sample.time
        rows.append((t, sample.joint_forces, cell.part.state.velocity.copy(), sample.internal_force, sample.axis_force))
    return verified, rows, cell


@settings(max_examples=6)
@given(merges())
def test_published_forces_obey_newton_and_the_part_follows_the_plan_rigidly(merge):
    model, initial, target = merge
    _, rows, cell = execute(model, initial, target)
    forces = np.array([row[1].sum(axis=0) for row in rows])
    velocity = np.array([row[2] for row in rows])
    # over every interval the mean force changes the momentum exactly: m dv = (sum f + m g) dt
    impulse = (forces + model.part_mass * model.gravity)[1:] * PERIOD
    np.testing.assert_allclose(model.part_mass * np.diff(velocity, axis=0), impulse, rtol=0, atol=1e-6)
    internal = np.abs(np.array([row[3] for row in rows])).max()
    assert internal < 20.0, internal  # synchronous drives; a lag of 1 um between two axes would show 10 N
    error_position, error_angle = cell.part.state.pose.distance_to(target)
    assert error_position < 2e-6 and error_angle < 1e-6


def test_the_dynamic_axis_forces_follow_the_plan_within_a_tenth_of_their_peak():
    """Default cell: the dynamic part of every axis force (less the static load at the plan's attitude) follows
    the plan's within 10 % of its peak while the part accelerates (measured 7.5 %). What remains is physics: each
    jerk switch rings the part on its compliant joints (14 Hz, damping 0.7) with about m dj / w; a light part with
    a fast jerk can exceed 10 % (a 2000 kg part on a random cell: 10.6 %). The forces are interval means, compared
    with the plan at the interval's middle."""
    model = load_model(default_model_path())
    initial = Pose.from_xyz_angles(np.array([20.0, -15.0, 10.0]) * 1e-3, np.radians([0.3, -0.2, 0.25]))
    verified, rows, _ = execute(model, initial, Pose.identity())
    times = np.array([row[0] for row in rows])
    plan = verified.plan.sample(np.clip(times - PERIOD / 2 - START, 0.0, verified.plan.duration))
    zero = np.zeros((len(times), 3))
    static = axis_forces(model, plan.rotation_matrix, zero, zero, zero, np.zeros((len(times), 12)))
    planned_dynamic = plan.axis_force - static
    simulated_dynamic = np.array([row[4].reshape(12) for row in rows]) - static
    accelerating = np.abs(plan.axis_acceleration).max(axis=1) > 1e-6
    deviation = np.abs(simulated_dynamic - planned_dynamic)[accelerating].max()
    print(f"dynamic axis forces within {deviation / np.abs(planned_dynamic).max():.1%} of their peak")
    assert deviation < 0.1 * np.abs(planned_dynamic).max(), (deviation, np.abs(planned_dynamic).max())


@settings(max_examples=4)
@given(merges())
def test_a_gap_caught_up_at_once_hears_each_command_when_it_was_sent(merge):
    """A coordinated stop heard mid-gap: one advance through the gap with the stop as an event moves the cell
    exactly as stepping to the stop's hearing and on did, and its forces are the mean over the whole gap."""
    model, initial, target = merge
    verified = plan_merge(model, MergeSpec(initial, target))
    trajectories = accepted_trajectories(model, verified, START)
    middle = START + 0.5 * verified.plan.duration
    stop = AuthorityGrant(START, StopRamp(middle + 0.05, 1.0, 10.0), True, "test", "a stop heard in the gap")
    cells = []
    for _ in range(2):
        cell = SimulatedCell(model, initial, stiffness=1e7, damping_ratio=0.7, bandwidth=100.0)
        for drive, trajectory in zip(cell.drives, trajectories, strict=True):
            drive.load(trajectory)
            drive.grant(AuthorityGrant(START, StopRamp(START + verified.plan.duration + 10.0, 5.0, 100.0), False), 0.0)
        cell.start(START - 0.1)
        cell.advance(middle - 0.3)
        cells.append(cell)
    stepped, caught_up = cells
    begin = stepped.time
    heard = middle + 0.013
    first = stepped.advance(heard)
    for drive in stepped.drives:
        drive.grant(stop, stepped.time)
    second = stepped.advance(middle + 1.0)
    events = [(heard, lambda now, drive=drive: drive.grant(stop, now)) for drive in caught_up.drives]
    sample = caught_up.advance(middle + 1.0, events)
    assert sample.time == second.time
    np.testing.assert_allclose(sample.position, second.position, rtol=0, atol=1e-12)
    np.testing.assert_allclose(caught_up.part.state.position, stepped.part.state.position, rtol=0, atol=1e-12)
    duration_first, duration_second = first.time - begin, second.time - first.time
    mean = (first.joint_forces * duration_first + second.joint_forces * duration_second) / (
        duration_first + duration_second
    )
    np.testing.assert_allclose(sample.joint_forces, mean, rtol=0, atol=1e-6)
    assert np.abs(sample.internal_force).max() < 20.0
