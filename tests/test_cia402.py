"""The whole cell through CANopen, as `make demo ARGS="--backend cia402"` runs it: the drivers as NMT masters of one
emulated CAN bus each (python-can-remote on loopback, served by merging-can-bus), the 12 CiA 402 drives emulated in
the simulated cell's process. The merge, the physics of the recorded forces on the default and an asymmetric
cell, and the CAN logs read back with python-can's own reader. Faults of this backend: tests/test_faults.py."""

import subprocess
import sys
from pathlib import Path

import can
import numpy as np
import pytest

from merging_bringup.bag_reader import read_recording
from merging_bringup.can_log import read_can_logs
from merging_bringup.report import executed_plan
from merging_core import cia402_profile as profile
from merging_core.canopen_config import load_canopen
from merging_core.system_model import default_model_path, load_model
from merging_ros.conversions import seconds
from tests.bag_checks import (
    assert_reference_within_limits,
    assert_strict_mcap,
    dynamic_force_deviation,
    newton_residual,
)

pytestmark = pytest.mark.system

ASYMMETRIC_CELL = Path(__file__).parent / "asymmetric_cell.yaml"


def run_cia402_demo(bags: Path, config: Path):
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "merging_bringup.demo",
            "--bags",
            str(bags),
            "--backend",
            "cia402",
            "--config",
            str(config),
        ],
        capture_output=True,
        text=True,
        timeout=240,
    )
    lines = [line for line in result.stdout.splitlines() if not line.startswith("[")]  # not the progress line
    assert result.returncode == 0, "\n".join(lines)[-3000:] + result.stderr[-3000:]
    return result, next(p for p in bags.iterdir() if (p / "metadata.yaml").exists())


@pytest.fixture(scope="module")
def cia402_run(tmp_path_factory):
    return run_cia402_demo(tmp_path_factory.mktemp("cia402"), default_model_path())


@pytest.fixture(scope="module")
def cia402_asymmetric_run(tmp_path_factory):
    return run_cia402_demo(tmp_path_factory.mktemp("cia402_asymmetric"), ASYMMETRIC_CELL)


def test_a_merge_through_canopen_ends_at_the_target_and_every_process_exits_cleanly(cia402_run):
    result, bag = cia402_run
    assert "within 0.1 mm / 0.001 deg" in result.stdout  # the demo also fails on any unclean exit (can_bus too)
    logs = bag.parent / f"{bag.name}_logs"
    for name in ("driver_positioner_1", "driver_positioner_4"):
        text = (logs / f"{name}.log").read_text()
        assert "operation enabled" in text and "tables of" in text, text[-2000:]
    report = (bag / "report.md").read_text()
    assert "## CAN buses" in report
    model = load_model(default_model_path())
    recording = read_recording(bag)
    assert_reference_within_limits(recording, model)
    assert np.abs(np.array(recording.internal_force)).max() <= 100.0
    assert_strict_mcap(bag)


@pytest.mark.parametrize(
    "run, config", [("cia402_run", default_model_path()), ("cia402_asymmetric_run", ASYMMETRIC_CELL)]
)
def test_the_forces_of_a_canopen_merge_obey_newton_and_follow_the_plan(request, run, config):
    """As for the sim backend (tests/test_merge_end_to_end.py): within 1 N of m (a - g) over 100 ms, and the
    dynamic axis forces within 10 % of their peak of the plan's."""
    _, bag = request.getfixturevalue(run)
    recording, model = read_recording(bag), load_model(config)
    assert newton_residual(recording, model) < 1.0
    deviation, peak = dynamic_force_deviation(recording, model)
    assert deviation < 0.1 * peak, (deviation, peak)


def longest_gap(stamps: list[float], start: float, end: float) -> float:
    """s: the longest interval of [start, end] without one of stamps."""
    inside = sorted(t for t in stamps if start <= t <= end)
    return float(np.diff([start, *inside, end]).max())


def test_the_can_logs_show_sync_pdos_and_heartbeats_of_every_drive(cia402_run):
    """Every bus's candump log, read back by python-can: SYNCs all through the motion, each answered by the
    synchronous TPDOs of each of its three drives, the authority RPDOs, heartbeats of each drive and of the master
    never missing for as long as their consumers allow, and no emergency before the motion's end (at shutdown the
    drives report their master's heartbeat lost: 0x8130). What the cell would have stopped on is the bound: a SYNC
    gap as long as the drivers' heartbeat timeout, a heartbeat missing for that long."""
    _, bag = cia402_run
    model = load_model(default_model_path())
    config, timeout = load_canopen(default_model_path()), model.supervision.heartbeat_timeout
    recording = read_recording(bag)
    event = executed_plan(recording)
    start, duration = seconds(event.plan.start_time), seconds(event.plan.duration)
    end = start + duration
    buses = {bus.name: bus for bus in read_can_logs(bag)}
    assert sorted(buses) == [p.name for p in model.positioners]
    synchronous = [
        base
        for kind, base in zip(profile.TPDO_TRANSMISSION, profile.TPDO_COB_BASES, strict=True)
        if kind == profile.SYNCHRONOUS
    ]
    assert synchronous
    for positioner, node_ids in zip(model.positioners, config.node_ids, strict=True):
        bus = buses[positioner.name]
        frames = list(can.CanutilsLogReader(bag / "can" / f"{positioner.name}.log"))
        syncs = [m.timestamp for m in frames if m.arbitration_id == 0x080 and start <= m.timestamp <= end]
        assert syncs and longest_gap(syncs, start, end) < timeout, (positioner.name, len(syncs))
        for node in node_ids:
            for base in synchronous:
                # each SYNC of the motion answered (the last one's answer may fall after the motion's end)
                answers = [m.timestamp for m in frames if m.arbitration_id == base + node and syncs[0] <= m.timestamp]
                answered = sum(1 for t in answers if t <= syncs[-1] + timeout)
                assert answered >= len(syncs), (positioner.name, node, hex(base), answered, len(syncs))
            heartbeats = [m.timestamp for m in frames if m.arbitration_id == 0x700 + node]
            assert longest_gap(heartbeats, start, end) < timeout, (positioner.name, node)
        master = [m.timestamp for m in frames if m.arbitration_id == 0x700 + config.master_node_id]
        assert longest_gap(master, start, end) < timeout, positioner.name
        for number in range(1, len(profile.RPDOS) + 1):
            assert bus.pdos[0x100 + 0x100 * number + node_ids[0]] >= 1
        early = [(round(t - start, 3), node, hex(code)) for t, node, code in bus.emergencies if t <= end]
        assert not early and all(code == profile.EMCY_HEARTBEAT for *_, code in bus.emergencies), (
            f"{positioner.name}: emergencies (s from the motion's start, node, code) before its end at "
            f"{duration:.3f} s: {early}; all: {bus.emergencies}"
        )
