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
from tests.bag_checks import assert_reference_within_limits, assert_strict_mcap, peak_internal_force, recorded_stop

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
    # the drives heard of no more (no report, heartbeats missing), or the authority they acknowledged running out
    # first (a driver held off under load checks later): the same stop, on the authority they hold
    "silence:part_sim@3s": ("unreachable", "hold an authority whose ramp begins"),
}
# N: the internal force of a stop that every axis makes on one ramp (measured 0 N): a few newtons of simulation
SAME_RAMP_FORCE = 10.0
# the lagging axis squeezes the part until it rests at its own degraded pace (measured 9.6 kN, 1.3 s: the README's
# fault table); a bound that a stop on the wrong ramp or an axis that never settles exceeds
LAG_FORCE, LAG_STANDSTILL = 15_000.0, 2.0


def lost_positioners(fault: str) -> tuple[str, ...]:
    """The positioners nothing is heard of after the stop: the fault kills their driver, or silences their bus (the
    part's forces, recorded by the simulation, still show how their drives stopped)."""
    kind, _, rest = fault.partition(":")
    target = rest.split("@")[0]
    if kind == "kill" and target.startswith("driver_"):
        return (target.removeprefix("driver_"),)
    return (target,) if kind == "bus_silence" else ()


STOP_TIME = 0.6  # s from the ramp start to rest: ~0.25 s from full speed within a_stop / j_stop, up to ~2 x that
# where the trajectory itself accelerates (the conservative one-pass design)


def assert_stopped_in_time(recording, stop, fault: str) -> None:
    """At rest within STOP_TIME of the ramp start. A silenced simulated cell publishes nothing until the demo resumes
    it after the merge; it then catches the silence up at once (its drives executing their authority and the stop
    meanwhile) and publishes its present: at rest already in the first sample of every positioner after the ramp."""
    if fault.startswith("silence:part_sim"):
        first = max(min(t for t in times if t >= stop.time) for times in recording.joint_time.values())
        assert stop.standstill_after <= first - stop.time + 1e-9, (stop.standstill_after, first - stop.time)
    else:
        assert stop.standstill_after <= STOP_TIME, stop.standstill_after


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
    _, bag, recording = run_demo(tmp_path, fault)
    model = load_model(default_model_path())
    lost = lost_positioners(fault)
    stop = recorded_stop(recording, model, lost)
    expected = STOPS[fault] if isinstance(STOPS[fault], tuple) else (STOPS[fault],)
    assert any(text in stop.reason for text in expected), stop.reason
    print(
        f"{fault}: stop by {stop.origin}, at rest {stop.standstill_after:.3f} s after the ramp start, peak internal "
        f"force {peak_internal_force(recording, stop):.1f} N, peak axis force {stop.peak_force_ratio:.3f} of limit"
    )
    if fault.startswith("lag"):
        # not within the force limits: the lagging axis' own loop (5 rad/s, no feed-forward) keeps falling behind
        # while the others brake within a_stop, and it settles at its own degraded pace
        assert stop.standstill_after <= LAG_STANDSTILL
        assert peak_internal_force(recording, stop) <= LAG_FORCE
    else:
        assert stop.peak_force_ratio < 1.0  # every axis force within its limit during the stop
        assert_stopped_in_time(recording, stop, fault)
    if fault.startswith("stall"):
        # the detecting driver's stop tracks the axis with the longest own stop: at rest within 1.05 x the shortest
        # stop any one axis allows from its state at the ramp start (measured 1.001), every axis within a_stop and
        # j_stop (assert_reference_within_limits below)
        axes = stop_axes(recording, model)
        ratio = max(axis.standstill for axis in axes) / max(axis.minimum_stop for axis in axes)
        print(f"{fault}: at rest {ratio:.4f} x the shortest stop any one axis allows")
        assert 1.0 - 1e-3 <= ratio <= 1.05, ratio
    if fault.startswith(("kill", "silence")):
        # the lost driver's (or the silent cell's) drives and the live ones stop on one ramp (measured 0 N)
        assert peak_internal_force(recording, stop) <= SAME_RAMP_FORCE
    gaps = lost_messages(recording)
    assert gaps and all(count == 0 for count in gaps.values()), gaps
    assert_reference_within_limits(recording, model, lost)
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
    _, bag, recording = run_demo(tmp_path, fault, "cia402")
    model = load_model(default_model_path())
    lost = lost_positioners(fault)
    stop = recorded_stop(recording, model, lost)
    expected = CIA402_STOPS[fault] if isinstance(CIA402_STOPS[fault], tuple) else (CIA402_STOPS[fault],)
    assert any(text in stop.reason for text in expected), stop.reason
    print(f"{fault}: at rest {stop.standstill_after:.3f} s, {peak_internal_force(recording, stop):.1f} N internal")
    assert peak_internal_force(recording, stop) <= SAME_RAMP_FORCE
    assert stop.peak_force_ratio < 1.0
    assert_stopped_in_time(recording, stop, fault)
    gaps = lost_messages(recording)
    assert gaps and all(count == 0 for count in gaps.values()), gaps
    assert_reference_within_limits(recording, model, lost)
    report = (bag / "report.md").read_text()
    assert "COORDINATED STOP" in report and "## CAN buses" in report


def test_cia402_driver_paused_for_a_tenth_of_a_second_changes_nothing(tmp_path):
    result, _, recording = run_demo(tmp_path, "pause:driver_positioner_2@3s:0.1s", "cia402")
    assert "within 0.1 mm / 0.001 deg" in result.stdout
    model = load_model(default_model_path())
    assert stop_metrics(recording, model) is None
    assert np.abs(np.array(recording.internal_force)).max() <= 100.0
    assert_reference_within_limits(recording, model)
