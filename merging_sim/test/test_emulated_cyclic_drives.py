"""The csp profile against emulated standard drives built from a vendor EDS, in one process on python-can's virtual
bus (the system tests run them in separate processes): bring-up from the EDS, a merge executed from a target per
SYNC, a lost master's drives quick-stopping on their own, and an EDS the profile cannot use refused."""

import threading
import time
from dataclasses import replace

import numpy as np
import pytest

from merging_axis_driver.cia402_bus import Cia402Error
from merging_axis_driver.cyclic_master import CyclicMaster
from merging_core import cia402_profile as profile
from merging_core import cia402_standard as standard
from merging_core.canopen_config import load_canopen
from merging_core.movement_authority import AuthorityGrant
from merging_core.path_stop import StopRamp
from merging_core.planner import MergeSpec, plan_merge
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_sim.emulated_cyclic_drives import CyclicPositionDrive, CyclicTarget, EmulatedCyclicDrives, QuickStop
from merging_sim.simulated_cell import SimulatedCell
from tests.cells import accepted_trajectories

LOOP = 0.01  # s, the simulation loop's period
HEARTBEAT_TIMEOUT = 0.3  # s


def test_the_interpolator_reaches_each_target_one_period_after_its_sync_and_quick_stops_on_its_own():
    drive = CyclicPositionDrive(np.array([0.01]))
    drive.take(CyclicTarget(1.0, 0.011, 0.02))
    position, velocity, _ = drive.demand(np.array([0.99, 1.0, 1.01, 1.02, 1.05]))
    np.testing.assert_allclose(position[:, 0], [0.01, 0.01, 0.0105, 0.011, 0.011])
    np.testing.assert_allclose(velocity[:, 0], [0.0, 0.05, 0.05, 0.0, 0.0])
    drive.take(CyclicTarget(1.02, 0.012, 0.02))
    drive.quick_stop(QuickStop(1.03, 0.5))  # at 0.0115 m, 0.05 m/s: 0.1 s and 2.5 mm to standstill
    drive.take(CyclicTarget(1.04, 0.02, 0.02))  # a quick-stopping drive takes no target
    position, velocity, acceleration = drive.demand(np.array([1.03, 1.08, 1.13, 1.2]))
    np.testing.assert_allclose(position[:, 0], [0.0115, 0.0115 + 0.05 * 0.05 - 0.25 * 0.05**2, 0.014, 0.014])
    np.testing.assert_allclose(velocity[:, 0], [0.05, 0.025, 0.0, 0.0], atol=1e-15)
    assert acceleration[1, 0] == -0.5 and acceleration[3, 0] == 0.0


class EmulatedCyclicCell:
    """The simulated cell with a standard CSP drive per axis (from eds) on four virtual buses and a CyclicMaster per
    bus; the cell runs in a loop thread as part_sim_node runs it."""

    def __init__(self, model, initial: Pose, channel: str, drive_profile: str, eds):
        self.model, self.epoch_ns = model, time.time_ns()
        config = load_canopen(default_model_path()).with_profile(drive_profile)
        self.config = replace(config, eds=eds)
        self.cell = SimulatedCell(model, initial, 1e7, 0.7, 100.0, axes_per_drive=1, drive_type=CyclicPositionDrive)
        self.buses, self.masters = [], []
        for index, (positioner, node_ids) in enumerate(zip(model.positioners, self.config.node_ids, strict=True)):
            units = profile.axis_units(positioner, self.config.increments_per_metre)
            positions = self.cell.servos.position[3 * index : 3 * index + 3]
            bus = EmulatedCyclicDrives(
                index, node_ids, units, self.config, str(self.config.eds_file()), positions, self.epoch_ns
            )
            bus.connect("virtual", f"{channel}{index}")
            master = CyclicMaster(positioner, node_ids, self.config, HEARTBEAT_TIMEOUT, 2e-4, time.time_ns)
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
            now = self.now()
            end = min([now, *(bus.frontier(now) for bus in self.buses)])
            events = sorted((e for bus in self.buses for e in bus.due_events(self.cell, end)), key=lambda e: e[0])
            sample = self.cell.advance(end, events)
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
        closing = [threading.Thread(target=end.close) for end in self.masters]
        closing += [threading.Thread(target=bus.disconnect) for bus in self.buses]
        for thread in closing:
            thread.start()
        for thread in closing:
            thread.join()


VENDOR = standard.VENDOR_EDS_DIRECTORY
# (profile, the public vendor EDS the drives are emulated from): a heartbeat consumer on the first two, node
# guarding and an interpolation buffer on the third
DRIVES = [
    ("csp", VENDOR / "ros2_canopen_cia402_slave.eds"),
    ("csp", VENDOR / "maxon_epos4.eds"),
    ("ip", VENDOR / "ingenia_everest_xcr.eds"),
]


@pytest.fixture(params=DRIVES, ids=lambda drives: f"{drives[0]}-{drives[1].stem}")
def emulated(request):
    name = request.node.name
    cell = EmulatedCyclicCell(load_model(default_model_path()), Pose.identity(), name[:12] + name[-12:], *request.param)
    yield cell
    cell.close()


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


def test_bring_up_enables_every_drive_in_its_mode_from_its_eds(emulated):
    emulated.bring_up()
    mode = emulated.config.profile.mode
    for bus, master in zip(emulated.buses, emulated.masters, strict=True):
        for drive, layout in zip(bus.drives, master.layouts, strict=True):
            assert drive.state == "OPERATION ENABLED" and drive.pdo_ready
            assert drive.mode == mode and drive.ip_active == (mode == standard.INTERPOLATED_POSITION)
            assert drive.period == pytest.approx(emulated.config.sync_period)
            if layout.guarding:  # life time: the heartbeat timeout
                assert drive.stored(standard.GUARD_TIME) * drive.stored(standard.LIFE_TIME_FACTOR) == 300
            else:
                assert drive.stored(profile.CONSUMER_HEARTBEAT, 1) == 127 << 16 | round(HEARTBEAT_TIMEOUT * 1e3)
            enabled = [n for n, pdo in drive.node.tpdo.map.items() if pdo.enabled]
            assert enabled == [1, 2] and [n for n, pdo in drive.node.rpdo.map.items() if pdo.enabled] == [1]
    reports = run_steps(emulated, [None] * 4, 0.3)
    for master, master_reports in zip(emulated.masters, reports, strict=True):
        assert master_reports, "no report on SYNC"
        last = master_reports[-1]
        assert all(profile.power_state(word) == "OPERATION ENABLED" for word in last.statuswords)
        if master.layouts[0].reports_force:
            assert np.all(last.force[2] > 0.0)  # the z axis carries the part
        else:
            assert np.all(np.isnan(last.force)) and any("0x6077" in why for why in master.unprotected())
        np.testing.assert_allclose(last.actual, last.demand, atol=1e-8)


def test_a_merge_executed_from_a_target_per_sync_ends_at_the_target(emulated):
    emulated.bring_up()
    model = emulated.model
    target = Pose.from_xyz_angles(np.array([1.5, -1.0, 0.8]) * 1e-3, np.radians([0.01, 0.0, -0.01]))
    verified = plan_merge(model, MergeSpec(Pose.identity(), target))
    start = emulated.now() + 1.0
    loaded = accepted_trajectories(model, verified, start)
    for master, trajectory in zip(emulated.masters, loaded, strict=True):
        master.load(trajectory)
    authority = StopRamp(start + verified.plan.duration + 5.0, 5.0, 100.0)
    grants = [AuthorityGrant(start, authority, False)] * 4
    reports = run_steps(emulated, grants, start - emulated.now() + verified.plan.duration + 0.5)
    error_position, error_angle = emulated.cell.part.state.pose.distance_to(target)
    assert error_position < 1e-5 and error_angle < 1e-6, (error_position, error_angle)
    # below the alarm: no driver stops on it (a set-point late for its SYNC is a hold of one period, which the four
    # masters and the cell sharing one interpreter here meet more often than separate processes do)
    internal = max(np.abs(sample.internal_force).max() for sample in emulated.samples)
    assert internal < model.supervision.internal_force_alarm, internal
    for trajectory, master_reports in zip(loaded, reports, strict=True):
        moving = [r for r in master_reports if r.stamp_ns * 1e-9 - emulated.epoch_ns * 1e-9 > start + 0.1]
        assert len(moving) >= verified.plan.duration / 0.2  # one per 0.2 s at least: the step loop aliases SYNC
        for report in moving:  # within the path tolerance: no driver stops on it (a late set-point is a hold)
            assert np.abs(report.demand - report.actual).max() < model.supervision.path_tolerance
        np.testing.assert_allclose(master_reports[-1].actual, trajectory.positions[-1], atol=2e-7)


def test_a_lost_master_leaves_its_drives_to_quick_stop_on_their_own(emulated):
    emulated.bring_up()
    run_steps(emulated, [None] * 4, 0.2)
    emulated.masters[0].close()
    deadline = time.monotonic() + 10.0
    while not all(d.state == "QUICK STOP ACTIVE" for d in emulated.buses[0].drives) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert all(drive.state == "QUICK STOP ACTIVE" and drive.heartbeat_lost for drive in emulated.buses[0].drives)
    assert all(drive.state == "OPERATION ENABLED" for bus in emulated.buses[1:] for drive in bus.drives)


@pytest.mark.parametrize(
    ("section", "key", "value", "why"),
    [
        ("607A", "PDOMapping", "0", "0x607A sub 0 is not PDO-mappable"),
        ("1000", "DefaultValue", "0x00020191", "device type 0x00020191 is not a CiA 402 drive"),
        ("6502", "DefaultValue", "0x25", r"supported drive modes 0x6502 = 0x00000025 lack cyclic synchronous"),
    ],
)
def test_a_drive_the_profile_cannot_use_is_refused_and_nothing_is_enabled(tmp_path, request, section, key, value, why):
    text = (VENDOR / "ros2_canopen_cia402_slave.eds").read_text()
    start = text.index(f"[{section}]")
    end = text.index("\n[", start)
    block = text[start:end]
    lines = [f"{key}={value}" if line.startswith(f"{key}=") else line for line in block.split("\n")]
    eds = tmp_path / "drive.eds"
    eds.write_text(text[:start] + "\n".join(lines) + text[end:])
    cell = EmulatedCyclicCell(load_model(default_model_path()), Pose.identity(), request.node.name[-20:], "csp", eds)
    try:
        with pytest.raises(Cia402Error, match=rf"drive 11( \(positioner_1_x\))?: .*{why}"):
            cell.masters[0].bring_up(cell.epoch_ns, threading.Event())
        assert all(drive.state == "SWITCH ON DISABLED" for drive in cell.buses[0].drives)
        assert not cell.masters[0].ready
    finally:
        cell.close()
