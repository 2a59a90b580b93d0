"""Faults injected into the running simulated cell (`merging-demo --inject`): each ends in the documented safe
behaviour, proven from the recorded bag.
A machine that holds a driver off for longer than the heartbeat timeout stops a merge: see tests/conftest.py."""

import subprocess
import sys

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from merging_bringup.bag_reader import read_recording
from merging_bringup.report import lost_messages, stop_axes, stop_metrics
from merging_core.system_model import default_model_path, load_model
from tests.bag_checks import assert_reference_within_limits, assert_strict_mcap, peak_internal_force

pytestmark = pytest.mark.system

STOPS = {
    "stall:positioner_2_z@4s": "positioner_2_z: following error",
    # the lagging axis' following error, or the internal-force alarm on whichever axis sees the mismatch first
    "lag:positioner_3_x@2s": ("positioner_3_x: following error", "departs from the planned"),
    "kill:driver_positioner_2@3s": "heartbeat of positioner_2 missing",
    "silence:part_sim@3s": "drive feed missing",
}
# a driver paused for less than the heartbeat timeout changes nothing: its drives execute their authority meanwhile
COMPLETES = ["kill:planner@3s", "kill:recorder@3s", "pause:driver_positioner_2@3s:0.1s", "pause:part_sim@3s:0.1s"]
# the cia402 backend (CANopen on the emulated buses): the drives' own faults, their heartbeats, a dead bus, a dead
# driver and a silent simulation stop the cell; a paused driver changes nothing
CIA402_STOPS = {
    "drive_fault:positioner_2_z@3s": "positioner_2_z: drive 23 EMCY 0x4310",
    "drive_heartbeat:positioner_2@3s": "heartbeat of drive 2",
    "bus_silence:positioner_2@3s": "drives of positioner_2 unreachable",
    "kill:driver_positioner_2@3s": "heartbeat of positioner_2 missing",
    "silence:part_sim@3s": "unreachable",
}


def run_demo(tmp_path, fault, backend="sim"):
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "merging_bringup.demo",
            "--bags",
            str(tmp_path),
            "--inject",
            fault,
            "--backend",
            backend,
        ],
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    bag = next(p for p in tmp_path.iterdir() if (p / "metadata.yaml").exists())
    return result, bag, read_recording(bag)


@pytest.mark.parametrize("fault", sorted(STOPS))
def test_fault_ends_in_a_coordinated_stop_within_limits(tmp_path, fault):
    result, bag, recording = run_demo(tmp_path, fault)
    model = load_model(default_model_path())
    stop = stop_metrics(recording, model)
    assert stop is not None, result.stdout[-2000:]
    expected = STOPS[fault] if isinstance(STOPS[fault], tuple) else (STOPS[fault],)
    assert any(text in stop.reason for text in expected), stop.reason
    if not fault.startswith("lag"):
        # every axis force stays within its limit during the stop. Not so for a lagging axis: its own loop (5 rad/s,
        # no feed-forward) keeps falling behind while the others brake within a_stop for ~0.27 s, so the mismatch
        # reaches ~0.6 mm (6 kN); it also settles at its own degraded pace.
        assert stop.peak_force_ratio < 1.0
        # from the ramp start: ~0.25 s from full speed within a_stop / j_stop, up to ~2 x that where the
        # trajectory itself accelerates (the conservative one-pass design)
        assert stop.standstill_after <= 0.6
    if fault.startswith("stall"):
        # the detecting driver's stop tracks the axis with the longest own stop: at rest within 1.05 x the shortest
        # stop any one axis allows from its state at the ramp start (measured 1.001), every axis within a_stop and
        # j_stop (assert_reference_within_limits below)
        axes = stop_axes(recording, model)
        ratio = max(axis.standstill for axis in axes) / max(axis.minimum_stop for axis in axes)
        assert 1.0 - 1e-3 <= ratio <= 1.05, ratio
    if fault.startswith(("kill", "silence")):
        # the lost driver's (or the silent cell's) drives and the live ones stop on one ramp (measured 0 N)
        assert peak_internal_force(recording, stop) <= 1000.0
    lost = lost_messages(recording)
    assert all(count == 0 for count in lost.values()), lost
    assert_reference_within_limits(recording, model)
    report = (bag / "report.md").read_text()
    assert "COORDINATED STOP" in report
    assert "axis_driver | positioner_" in report and "| ERROR |" in report  # the drivers' diagnostics saw the stop


@pytest.mark.parametrize("fault", COMPLETES)
def test_planner_or_recorder_loss_or_a_short_pause_does_not_stop_the_merge(tmp_path, fault):
    result, bag, recording = run_demo(tmp_path, fault)
    assert "within 0.1 mm / 0.001 deg" in result.stdout
    model = load_model(default_model_path())
    assert stop_metrics(recording, model) is None
    assert np.abs(np.array(recording.internal_force)).max() <= 100.0
    assert_reference_within_limits(recording, model)
    if "recorder" in fault:
        assert (bag / f"{bag.name}_0.mcap.truncated").exists()
        with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
            count = sum(1 for connection, _, raw in reader.messages() if reader.deserialize(raw, connection.msgtype))
        assert count > 1000  # everything up to the last complete chunk, before the kill at 3 s
        assert np.max(recording.part_time) - np.min(recording.part_time) > 2.0
        assert_strict_mcap(bag)  # the recovered bag


@pytest.mark.parametrize("fault", sorted(CIA402_STOPS))
def test_cia402_fault_ends_in_a_coordinated_stop_without_internal_force(tmp_path, fault):
    """Measured: 0 N of internal force in each (the stop begins where every drive hears it first, or, for drives
    that cannot be reached, on the authority they acknowledged)."""
    result, bag, recording = run_demo(tmp_path, fault, "cia402")
    model = load_model(default_model_path())
    stop = stop_metrics(recording, model)
    assert stop is not None, result.stdout[-2000:]
    assert CIA402_STOPS[fault] in stop.reason, stop.reason
    assert peak_internal_force(recording, stop) <= 1000.0
    assert stop.peak_force_ratio < 1.0 and stop.standstill_after <= 0.6
    lost = lost_messages(recording)
    assert all(count == 0 for count in lost.values()), lost
    assert_reference_within_limits(recording, model)
    report = (bag / "report.md").read_text()
    assert "COORDINATED STOP" in report and "## CAN buses" in report


def test_cia402_driver_paused_for_a_tenth_of_a_second_changes_nothing(tmp_path):
    result, _, recording = run_demo(tmp_path, "pause:driver_positioner_2@3s:0.1s", "cia402")
    assert "within 0.1 mm / 0.001 deg" in result.stdout
    model = load_model(default_model_path())
    assert stop_metrics(recording, model) is None
    assert np.abs(np.array(recording.internal_force)).max() <= 100.0
    assert_reference_within_limits(recording, model)
