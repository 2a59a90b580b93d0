"""The cia402 backend against the emulated drives, in one process on python-can's virtual bus (the system tests run
them in separate processes): bring-up through the CiA 402 state machine, a merge executed by 12 drives from their
downloaded tables under authority, the reports, and the faults a master must see."""

import threading
import time

import numpy as np
import pytest

from merging_axis_driver.cia402_master import Cia402Error, Cia402Master
from merging_core import cia402_profile as profile
from merging_core.canopen_config import load_canopen
from merging_core.movement_authority import AuthorityGrant
from merging_core.path_stop import StopRamp
from merging_core.planner import MergeSpec, plan_merge
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_ros.node_runner import poll_until
from merging_sim.emulated_drives import EmulatedPositionerDrives
from merging_sim.simulated_cell import SimulatedCell
from tests.cells import accepted_trajectories

LOOP = 0.01  # s, the simulation loop's period


class EmulatedCell:
    """The simulated cell with a CiA 402 drive per axis on four virtual buses, and a master per bus; the cell runs
    in a loop thread as part_sim_node runs it."""

    def __init__(self, model, initial: Pose, channel: str):
        self.model, self.epoch_ns = model, time.time_ns()
        config = load_canopen(default_model_path())
        self.cell = SimulatedCell(model, initial, 1e7, 0.7, 100.0, axes_per_drive=1)
        self.buses, self.masters = [], []
        for index, (positioner, node_ids) in enumerate(zip(model.positioners, config.node_ids, strict=True)):
            bus = EmulatedPositionerDrives(
                index, node_ids, profile.axis_units(positioner, config.increments_per_metre), config, self.epoch_ns
            )
            bus.connect("virtual", f"{channel}{index}")
            master = Cia402Master(positioner, node_ids, config, 0.3, 2e-4, time.time_ns)
            master.connect("virtual", f"{channel}{index}")
            self.buses.append(bus)
            self.masters.append(master)
        self.samples = []
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def now(self) -> float:
        return (time.time_ns() - self.epoch_ns) * 1e-9

    def _run(self) -> None:
        self.cell.start(self.now())
        while not self.done.is_set():
            for bus in self.buses:
                bus.hand_over(self.cell, self.cell.time)
            sample = self.cell.advance(self.now())
            if sample is not None:
                self.samples.append(sample)
                for bus in self.buses:
                    bus.report(self.cell, sample)
            for bus in self.buses:
                bus.tick(self.now())
            time.sleep(LOOP)

    def bring_up(self) -> None:
        stop = threading.Event()
        for master in self.masters:
            master.bring_up(self.epoch_ns, stop)

    def close(self) -> None:
        self.done.set()
        self.thread.join()
        closing = [threading.Thread(target=end.disconnect) for end in (*self.buses, *(m.network for m in self.masters))]
        for thread in closing:
            thread.start()
        for thread in closing:
            thread.join()


@pytest.fixture
def emulated(request):
    model = load_model(default_model_path())
    cell = EmulatedCell(model, Pose.identity(), request.node.name[:20])
    yield cell
    cell.close()


LOAD_TIME = 5.0  # s from planning to the start: the four tables download meanwhile (a hang, not load, exceeds it)


def run_steps(emulated, grants, duration: float, period: float = 0.02):
    """Step every master for duration (s); grants: per master, the grant to send (or None). Returns the reports."""
    reports = [[] for _ in emulated.masters]
    end = time.monotonic() + duration
    while time.monotonic() < end:
        for k, master in enumerate(emulated.masters):
            report = master.step(grants[k])
            if report is not None:
                reports[k].append(report)
        time.sleep(period)
    return reports


def test_bring_up_enables_every_drive_in_the_buffered_table_mode(emulated):
    emulated.bring_up()
    for bus in emulated.buses:
        assert [drive.state for drive in bus.drives] == ["OPERATION ENABLED"] * 3
        for drive in bus.drives:
            assert drive.pdo_ready and drive.node.nmt.state == "OPERATIONAL"
            assert drive._mode_ready()
    reports = run_steps(emulated, [None] * 4, 0.3)
    for master_reports in reports:
        assert master_reports, "no report on SYNC"
        last = master_reports[-1]
        assert all(profile.power_state(word) == "OPERATION ENABLED" for word in last.statuswords)
        assert np.all(last.force[2] > 0.0)  # the z axis carries the part
    assert all(len(master.heartbeats) == 3 for master in emulated.masters)


def test_a_merge_executed_by_twelve_drives_from_their_tables_ends_at_the_target(emulated):
    emulated.bring_up()
    model = emulated.model
    target = Pose.from_xyz_angles(np.array([1.5, -1.0, 0.8]) * 1e-3, np.radians([0.01, 0.0, -0.01]))
    verified = plan_merge(model, MergeSpec(Pose.identity(), target))
    start = emulated.now() + LOAD_TIME
    loaded = accepted_trajectories(model, verified, start)
    for master, trajectory in zip(emulated.masters, loaded, strict=True):
        master.load(trajectory)
    assert emulated.now() < start, f"the four tables took longer than {LOAD_TIME} s to download"
    authority = StopRamp(start + verified.plan.duration + 5.0, 5.0, 100.0)
    grants = [AuthorityGrant(start, authority, False)] * 4
    reports = run_steps(emulated, grants, start - emulated.now() + verified.plan.duration + 0.5)
    error_position, error_angle = emulated.cell.part.state.pose.distance_to(target)
    assert error_position < 1e-5 and error_angle < 1e-6, (error_position, error_angle)
    internal = max(np.abs(sample.internal_force).max() for sample in emulated.samples)
    assert internal < 50.0, internal
    # each drive acknowledged the authority, and the reports follow the trajectory the drives execute
    for master in emulated.masters:
        assert master.held_ramp().start == pytest.approx(authority.start, abs=1e-9)
    for trajectory, master_reports in zip(loaded, reports, strict=True):
        moving = [r for r in master_reports if start + 0.1 < r.stamp_ns * 1e-9 - emulated.epoch_ns * 1e-9]
        assert moving
        for report in moving[::10]:
            assert np.abs(report.demand - report.actual).max() < 2e-5
            planned = trajectory.sample(report.stamp_ns * 1e-9 - emulated.epoch_ns * 1e-9)
            # the latched step is about one loop period older than the SYNC (a_max 10 mm/s^2; 30 ms allowed)
            np.testing.assert_allclose(report.demand_velocity, planned.velocity, atol=0.01 * 0.03)
        final = master_reports[-1]
        np.testing.assert_allclose(final.actual, trajectory.positions[-1], atol=2e-7)


def test_a_drive_fault_raises_its_emergency_and_its_fault_bit(emulated):
    emulated.bring_up()
    bus, master = emulated.buses[1], emulated.masters[1]
    bus.drives[2].fault(profile.EMCY_DRIVE_FAULT)
    reports = run_steps(emulated, [None] * 4, 0.2)
    assert reports[1]
    reason, on_path = master.drive_fault()
    assert reason.startswith("positioner_2_z: drive 23 EMCY 0x4310") and on_path, reason  # a controlled stop
    reason, on_path = master.drive_fault()
    assert "positioner_2_z: drive 23 reports FAULT" in reason and not on_path, reason
    assert emulated.masters[0].drive_fault() is None


def test_drives_whose_heartbeat_stops_or_whose_bus_falls_silent_are_seen_so(emulated):
    emulated.bring_up()
    run_steps(emulated, [None] * 4, 0.3)
    emulated.buses[0].heartbeats_stopped = True
    emulated.buses[3].network.silent = True
    time.sleep(0.1)  # a heartbeat already on its way still arrives
    silence_ns = time.time_ns()
    before = [dict(master.heartbeats) for master in emulated.masters]
    reports = run_steps(emulated, [None] * 4, 0.5)
    assert emulated.masters[0].heartbeats == before[0]  # no heartbeat, reports still come
    assert reports[0][-1].stamp_ns > silence_ns
    assert emulated.masters[3].heartbeats == before[3]
    assert not [report for report in reports[3] if report.stamp_ns > silence_ns]
    assert emulated.masters[1].heartbeats != before[1]
    # the drives of the silent bus lose their master's heartbeat: they raise EMCY (which nobody can hear)
    assert all(drive.heartbeat_lost for drive in emulated.buses[3].drives)


def test_the_master_heartbeat_goes_on_while_its_loop_is_held_off_and_ends_when_it_closes(emulated):
    """The master heartbeat is the interface's cyclic transmission: a driver whose loop does not step for twice the
    drives' consumer time (0.3 s here) leaves it going; closing the master ends it, and only its drives lose it."""
    emulated.bring_up()
    run_steps(emulated, [None] * 4, 0.3)
    heard = [bus.master_heard for bus in emulated.buses]
    time.sleep(0.6)
    # heard again while no loop steps: the heartbeat is the interface's, not the loop's
    assert poll_until(
        lambda: all(bus.master_heard > h for bus, h in zip(emulated.buses, heard, strict=True)), 10.0, 0.01
    ), "the master heartbeat stopped with the loop"
    assert not any(drive.heartbeat_lost for bus in emulated.buses for drive in bus.drives)
    emulated.masters[0].close()
    time.sleep(0.6)
    assert all(drive.heartbeat_lost for drive in emulated.buses[0].drives)
    assert not any(drive.heartbeat_lost for bus in emulated.buses[1:] for drive in bus.drives)


def test_a_table_is_refused_unless_the_drive_is_enabled_in_the_table_mode(emulated):
    model = emulated.model
    verified = plan_merge(model, MergeSpec(Pose.identity(), Pose.from_xyz_angles(np.array([1e-3, 0, 0]), np.zeros(3))))
    trajectory = accepted_trajectories(model, verified, emulated.now() + 1.0)[0]
    master = emulated.masters[0]
    master.epoch_ns = emulated.epoch_ns
    with pytest.raises(Cia402Error, match=r"drive 11 \(positioner_1_x\): table refused"):
        master.load(trajectory)
