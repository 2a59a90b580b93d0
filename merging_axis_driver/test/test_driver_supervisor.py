"""The driver's decisions without processes: four DriverSupervisors, one per positioner, exchange their commands
and stops in-process every loop step over a planned merge, fed with drive reports that follow the plan, and each
row of the fault table (docs/faults.md) is injected in turn: who announces which stop, on which ramp, when, and
that every driver ends holding on the path (or finishes at the target when nothing is wrong)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pytest

from merging_axis_driver.driver_supervisor import (
    ARMING_DEADLINE,
    REACHABLE,
    Condition,
    DriverState,
    DriverSupervisor,
    DriveSample,
    StopCause,
)
from merging_core.movement_authority import AUTHORITY_MARGIN, HeardCommand
from merging_core.path_stop import STOP_LEAD, StopCommand, StopRamp
from merging_core.planner import MergeSpec, plan_merge
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from tests.cells import accepted_trajectories

PERIOD = 0.02  # s, the drivers' default loop
START = 100.0  # s after the epoch: the trajectories' common start
FAULT_AT = START + 0.5  # s: while every axis moves
NAMES = [f"positioner_{i}" for i in range(1, 5)]
MODEL = load_model(default_model_path())
INITIAL = Pose.from_xyz_angles(np.array([4e-3, -3e-3, 2e-3]), np.radians([0.02, -0.01, 0.02]))


@dataclass
class Monitor:
    """A backend's knowledge of its drives beyond their reports, as the test sets it (the sim's: nothing)."""

    watches_bus: bool = False
    fault: tuple[str, bool] | None = None
    heartbeats: dict[str, int] = field(default_factory=dict)
    held: StopRamp | None = None
    waiting: list[str] = field(default_factory=list)

    def drive_fault(self):
        fault, self.fault = self.fault, None
        return fault

    def heartbeat_times(self):
        return self.heartbeats

    def held_ramp(self):
        return self.held

    def unarmed(self):
        return self.waiting


def ns(t: float) -> int:
    return round(t * 1e9)


def heard(grant, stamp: float) -> HeardCommand:
    if grant is None:
        return HeardCommand(stamp, 0.0, 0.0, 0.0, 0.0, 0.0, False)
    ramp = grant.ramp
    return HeardCommand(
        stamp, grant.trajectory_start, ramp.start, *ramp.shape, grant.stopping, grant.origin, grant.reason
    )


class Cell:
    """The four drivers of a planned merge and what they hear; faults are functions of time set on it."""

    def __init__(self):
        verified = plan_merge(MODEL, MergeSpec(INITIAL, Pose.identity()))
        self.duration = verified.plan.duration
        trajectories = accepted_trajectories(MODEL, verified, START, with_forces=True)
        self.trajectories = dict(zip(NAMES, trajectories, strict=True))
        self.drivers = {name: DriverSupervisor(MODEL, name, PERIOD, 0, f"/{name}/axis_driver") for name in NAMES}
        self.monitors = {name: Monitor() for name in NAMES}
        self.announced = []  # (t, driver, Announcement)
        self.silent_from = {}  # driver -> t from which its commands are no longer heard (killed)
        self.feed_stale_from = {}  # driver -> t from which its drives' reports stop
        self.error = {}  # driver -> (t from, (3,) following error m)
        self.force_offset = {}  # driver -> (t from, (3,) N added to the planned force)
        for name, driver in self.drivers.items():
            for peer in NAMES:
                if peer != name:
                    driver.peer_trajectories[peer] = self.trajectories[peer]

    def accept(self, rejecting=()) -> None:
        for name, driver in self.drivers.items():
            if name not in rejecting:
                driver.accept(self.trajectories[name])
            else:
                driver.reject("joint names do not match")

    def sample(self, name: str, t: float) -> DriveSample | None:
        stale = self.feed_stale_from.get(name)
        stamp = t - PERIOD if stale is None or t < stale else stale
        trajectory = self.trajectories[name]
        force = trajectory.planned_effort(max(stamp, START))
        error = np.zeros(3)
        if name in self.error and stamp >= self.error[name][0]:
            error = self.error[name][1]
        if name in self.force_offset and stamp >= self.force_offset[name][0]:
            force = force + self.force_offset[name][1]
        return DriveSample(stamp, trajectory.sample(max(stamp, START)).position, error, force)

    def run(self, until: float, since: float = START - 1.0) -> None:
        for k in range(round((until - since) / PERIOD)):
            t = since + k * PERIOD
            grants = {name: driver.command(ns(t)) for name, driver in self.drivers.items()}
            for name, grant in grants.items():
                if t >= self.silent_from.get(name, math.inf):
                    continue
                for peer, driver in self.drivers.items():
                    if peer != name:
                        driver.peer_commands[name] = heard(grant, t)
            for name, driver in self.drivers.items():
                if t >= self.silent_from.get(name, math.inf):
                    continue
                driver.drive_sample = self.sample(name, t)
                for announcement in driver.supervise(ns(t), self.monitors[name]):
                    self.announced.append((t, name, announcement))
                    for other in self.drivers.values():
                        if other is not driver:
                            other.hear_stop(StopCommand(announcement.ramp, driver.origin, announcement.reason))

    def states(self, alive=NAMES) -> set[DriverState]:
        return {self.drivers[name].status.state for name in alive}


def bus_drives(cell: Cell) -> None:
    """Drives on a bus the backend watches (cia402), every heartbeat heard just now."""
    for monitor in cell.monitors.values():
        monitor.watches_bus = True


@pytest.fixture
def cell() -> Cell:
    return Cell()


def the_stop(cell: Cell, alive=NAMES):
    """The one coordinated stop of the run: (time announced, driver, announcement); every live driver holds."""
    assert cell.announced, "no stop announced"
    ramps = {(round(a.ramp.start, 9), *np.round(a.ramp.shape, 9)) for _, _, a in cell.announced}
    assert len(ramps) == 1, ramps  # every driver that announced designed the same ramp
    assert cell.states(alive) == {DriverState.HOLDING}, {n: cell.drivers[n].status for n in alive}
    return cell.announced[0]


def test_without_a_fault_every_driver_finishes_its_trajectory(cell):
    cell.accept()
    cell.run(START + cell.duration + 0.5)
    assert cell.announced == []
    assert cell.states() == {DriverState.IDLE}
    assert all(d.status.message == "trajectory finished" and d.armed for d in cell.drivers.values())
    assert all(d.longest_silence < 2 * PERIOD for d in cell.drivers.values())


def test_before_the_common_start_supervision_ignores_the_drives(cell):
    cell.accept()
    cell.error["positioner_2"] = (START - 0.9, np.array([0.0, 0.0, 1e-3]))  # 1 mm, but nothing moves yet
    cell.run(START - 0.05)
    assert cell.announced == [] and cell.states() == {DriverState.FOLLOWING}


@pytest.mark.parametrize(
    "fault, text",
    [
        ("error", "positioner_2_z: following error 0.300 mm exceeds the path tolerance 0.200 mm"),
        ("force_limit", "positioner_2_x: axis force"),
        ("force_departure", "departs from the planned"),
    ],
)
def test_a_supervision_fault_stops_every_axis_on_one_ramp_after_the_stop_lead(cell, fault, text):
    cell.accept()
    if fault == "error":
        cell.error["positioner_2"] = (FAULT_AT, np.array([0.0, 0.0, 0.3e-3]))
    elif fault == "force_limit":
        cell.force_offset["positioner_2"] = (FAULT_AT, np.array([6000.0, 0.0, 0.0]))
    else:
        cell.force_offset["positioner_2"] = (FAULT_AT, np.array([0.0, 0.0, 1100.0]))
    cell.run(START + cell.duration + 1.0)
    t, driver, announcement = the_stop(cell)
    assert driver == "positioner_2" and announcement.cause is StopCause.SUPERVISION
    assert text in announcement.reason, announcement.reason
    assert FAULT_AT <= t <= FAULT_AT + 2 * PERIOD
    assert t + STOP_LEAD <= announcement.ramp.start <= t + STOP_LEAD + 0.011  # on the 10 ms grid
    assert all(
        d.status.message.startswith("stopped on the path: /positioner_2/axis_driver") for d in cell.drivers.values()
    )


def test_a_force_departure_just_below_the_alarm_is_no_fault(cell):
    cell.accept()
    cell.force_offset["positioner_2"] = (FAULT_AT, np.array([0.0, 0.0, 0.95 * MODEL.supervision.internal_force_alarm]))
    cell.run(START + cell.duration + 0.5)
    assert cell.announced == [] and cell.states() == {DriverState.IDLE}


def test_the_own_drive_feed_falling_silent_stops_the_cell(cell):
    cell.accept()
    cell.feed_stale_from["positioner_3"] = FAULT_AT
    cell.run(START + cell.duration + 1.0)
    t, driver, announcement = the_stop(cell)
    assert driver == "positioner_3" and "drive feed missing" in announcement.reason
    assert t - FAULT_AT >= MODEL.supervision.heartbeat_timeout


def test_a_lost_peer_is_stopped_on_the_ramp_its_drives_follow(cell):
    """A killed driver: its peers hear its commands stop; they announce its last authority, which its drives keep."""
    cell.accept()
    cell.silent_from["positioner_4"] = FAULT_AT
    cell.run(START + cell.duration + 1.0)
    alive = NAMES[:3]
    last = cell.drivers["positioner_1"].peer_commands["positioner_4"].grant().ramp
    t, _, announcement = the_stop(cell, alive)
    assert announcement.cause is StopCause.PEER_LOST and "heartbeat of positioner_4 missing" in announcement.reason
    assert announcement.ramp.start == pytest.approx(last.start, abs=1e-9)
    assert announcement.ramp.shape == pytest.approx(last.shape)
    assert t - FAULT_AT < MODEL.supervision.heartbeat_timeout + 3 * PERIOD


def test_a_driver_that_rejected_its_trajectory_makes_its_peers_stop_before_anything_moves(cell):
    cell.accept(rejecting=("positioner_4",))
    cell.run(START + 1.0)
    t, _, announcement = the_stop(cell, NAMES[:3])
    assert announcement.cause is StopCause.NOT_READY
    assert "not ready 300 ms before the start" in announcement.reason and "positioner_4's driver" in announcement.reason
    assert START - ARMING_DEADLINE <= t < START - ARMING_DEADLINE + 2 * PERIOD
    assert announcement.ramp.start >= t + AUTHORITY_MARGIN  # it begins about at the start: nothing moves
    rejected = cell.drivers["positioner_4"].status
    assert rejected.condition is Condition.REJECTED and rejected.state is DriverState.IDLE


def test_drives_that_took_no_authority_stop_the_cell_naming_them(cell):
    bus_drives(cell)
    cell.accept()
    cell.monitors["positioner_1"].waiting = ["drive 11 (positioner_1_x)"]
    cell.run(START + 1.0)
    _, driver, announcement = the_stop(cell)
    assert driver == "positioner_1" and announcement.cause is StopCause.NOT_READY
    assert "drive 11 (positioner_1_x)" in announcement.reason


@pytest.mark.parametrize("on_path, lead", [(True, AUTHORITY_MARGIN), (False, STOP_LEAD)])
def test_a_drive_fault_stops_the_cell_later_when_the_drives_still_follow_the_path(cell, on_path, lead):
    bus_drives(cell)
    cell.accept()
    cell.run(FAULT_AT)
    cell.monitors["positioner_2"].fault = ("positioner_2_y: drive 22 EMCY 0x4310", on_path)
    cell.run(START + cell.duration + 1.0, since=FAULT_AT)
    t, driver, announcement = the_stop(cell)
    assert driver == "positioner_2" and announcement.cause is StopCause.DRIVE_FAULT
    assert t + lead <= announcement.ramp.start <= t + lead + 0.011


def test_a_drive_heartbeat_missing_while_its_reports_come_stops_the_cell(cell):
    bus_drives(cell)
    cell.accept()
    heartbeat = cell.monitors["positioner_3"].heartbeats
    cell.run(FAULT_AT)
    heartbeat.update({"drive 31": ns(FAULT_AT), "drive 32": ns(FAULT_AT - 10.0), "drive 33": ns(FAULT_AT)})
    cell.run(START + cell.duration + 1.0, since=FAULT_AT)
    *_, announcement = the_stop(cell)
    assert (
        announcement.cause is StopCause.DRIVE_HEARTBEAT
        and "heartbeat of drive 32 (positioner_3)" in announcement.reason
    )


def test_unreachable_drives_are_stopped_on_the_authority_they_acknowledged(cell):
    bus_drives(cell)
    cell.accept()
    cell.run(FAULT_AT)
    held = cell.drivers["positioner_1"].clock.ramp  # the authority its drives acknowledged
    monitor = cell.monitors["positioner_1"]
    monitor.held = held
    monitor.heartbeats = {"drive 11": ns(FAULT_AT), "drive 12": ns(FAULT_AT), "drive 13": ns(FAULT_AT)}
    cell.feed_stale_from["positioner_1"] = FAULT_AT
    cell.run(START + cell.duration + 1.0, since=FAULT_AT)
    t, driver, announcement = the_stop(cell)
    assert driver == "positioner_1" and announcement.cause is StopCause.DRIVES_UNREACHABLE
    assert announcement.ramp.start == pytest.approx(held.start, abs=1e-9)
    assert REACHABLE < t - FAULT_AT <= MODEL.supervision.heartbeat_timeout + 2 * PERIOD


def test_drives_that_stopped_taking_extensions_are_stopped_on_the_authority_they_hold(cell):
    bus_drives(cell)
    cell.accept()
    cell.run(FAULT_AT)
    held = cell.drivers["positioner_2"].clock.ramp
    cell.monitors["positioner_2"].held = held  # from now on, the drives keep to this one
    cell.run(START + cell.duration + 1.0, since=FAULT_AT)
    t, driver, announcement = the_stop(cell)
    assert driver == "positioner_2" and announcement.cause is StopCause.AUTHORITY_LAGGING
    assert announcement.ramp.start == pytest.approx(held.start, abs=1e-9)
    assert held.start - t < AUTHORITY_MARGIN


def test_a_stop_request_becomes_one_stop_that_every_driver_designs_alike(cell):
    cell.accept()
    cell.run(FAULT_AT)
    for driver in cell.drivers.values():
        driver.hear_stop(StopCommand(None, "/merging_panel", "operator stop from the panel"))
    cell.run(START + cell.duration + 1.0, since=FAULT_AT)
    the_stop(cell)
    assert {announcement.cause for _, _, announcement in cell.announced} == {StopCause.REQUESTED}
    assert "/merging_panel: operator stop from the panel" in cell.announced[0][2].reason


def test_a_stop_heard_before_the_trajectory_was_accepted_applies_to_it(cell):
    """A stop announced while a driver still loaded its trajectory: it is kept, and followed once it is taken."""
    early = cell.drivers["positioner_1"]
    ramp = StopRamp(START + 0.2, 20.0, 400.0)
    early.hear_stop(StopCommand(ramp, "/positioner_2/axis_driver", "not ready"))
    cell.run(START - 0.8, since=START - 1.0)  # heard while holding no trajectory
    cell.accept()
    cell.run(START + 1.5, since=START - 0.8)
    assert early.status.state is DriverState.HOLDING and "not ready" in early.status.message


def test_unreachable_drives_that_acknowledged_nothing_get_a_stop_designed_for_them(cell):
    bus_drives(cell)
    cell.accept()
    cell.feed_stale_from["positioner_1"] = FAULT_AT
    cell.run(START + cell.duration + 1.0)
    t, driver, announcement = the_stop(cell)
    assert driver == "positioner_1" and announcement.cause is StopCause.DRIVE_FAULT
    assert "drives of positioner_1 unreachable: no report for" in announcement.reason
    assert t + AUTHORITY_MARGIN <= announcement.ramp.start <= t + AUTHORITY_MARGIN + 0.011
