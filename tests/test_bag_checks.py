"""The bag checks of the system tests judge what is there and fail on what is missing: shown on recordings made
here, a complete one with a stop and the same one empty, without its stop, missing one positioner, or with nothing
recorded after the stop. ROS-free (no node is started)."""

import copy
from pathlib import Path

import numpy as np
import pytest

from merging_bringup.bag_reader import MergeRecording
from merging_bringup.report import stop_metrics
from tests.bag_checks import assert_reference_within_limits, recorded_stop

PERIOD_NS = 20_000_000  # the drivers' 50 Hz
STOP = 1.0  # s: the ramp start
COUNT = 100  # samples of each series: 2 s


def complete_recording(model) -> MergeRecording:
    """Four positioners moving at 1 mm/s that stop on one ramp at STOP (0.2 s at 5 mm/s^2) and are recorded to rest,
    with the part's forces."""
    recording = MergeRecording(Path("made-here"))
    times_ns = np.arange(COUNT, dtype=np.int64) * PERIOD_NS
    times = times_ns * 1e-9
    braking = np.clip(times - STOP, 0.0, 0.2)
    velocity = np.where(times < STOP, 1e-3, 1e-3 - 5e-3 * braking)
    acceleration = np.where((times >= STOP) & (times < STOP + 0.2), -5e-3, 0.0)
    for positioner in model.positioners:
        name = positioner.name
        recording.reference_time_ns[name] = times_ns.tolist()
        recording.reference_velocity[name] = np.repeat(velocity[:, None], 3, axis=1).tolist()
        recording.reference_acceleration[name] = np.repeat(acceleration[:, None], 3, axis=1).tolist()
        recording.joint_time[name] = times.tolist()
        recording.joint_velocity[name] = np.repeat(velocity[:, None], 3, axis=1).tolist()
    recording.force_time = times.tolist()
    recording.axis_force = np.full((COUNT, 12), 100.0).tolist()
    recording.internal_force = np.zeros((COUNT, 12)).tolist()
    recording.path_stops = [(STOP, "/positioner_1/axis_driver", "made here")]
    return recording


def without(recording: MergeRecording, positioner: str) -> MergeRecording:
    reduced = copy.deepcopy(recording)
    for series in ("reference_time_ns", "reference_velocity", "reference_acceleration", "joint_time", "joint_velocity"):
        getattr(reduced, series).pop(positioner)
    return reduced


def cut_at_the_stop(recording: MergeRecording) -> MergeRecording:
    """Nothing recorded from the ramp start on (a recorder or a cell that went silent)."""
    cut = copy.deepcopy(recording)
    keep = int(STOP * 1e9) // PERIOD_NS
    for series in (cut.reference_time_ns, cut.reference_velocity, cut.reference_acceleration):
        for name in series:
            series[name] = series[name][:keep]
    for name in cut.joint_time:
        cut.joint_time[name], cut.joint_velocity[name] = cut.joint_time[name][:keep], cut.joint_velocity[name][:keep]
    cut.force_time, cut.axis_force, cut.internal_force = (
        x[:keep] for x in (cut.force_time, cut.axis_force, cut.internal_force)
    )
    return cut


def test_a_complete_recording_passes_and_says_what_it_judged(model):
    recording = complete_recording(model)
    assert_reference_within_limits(recording, model)
    stop = recorded_stop(recording, model)
    assert stop.at_rest == tuple(p.name for p in model.positioners)
    assert stop.standstill_after == pytest.approx(0.2, abs=PERIOD_NS * 1e-9)


def test_an_empty_recording_is_rejected(model):
    empty = MergeRecording(Path("empty"))
    with pytest.raises(AssertionError, match="no executed reference of"):
        assert_reference_within_limits(empty, model)
    with pytest.raises(AssertionError, match="no coordinated stop"):
        recorded_stop(empty, model)


def test_a_recording_without_its_stop_is_rejected_where_a_stop_is_expected(model):
    recording = complete_recording(model)
    recording.path_stops = []
    assert stop_metrics(recording, model) is None
    with pytest.raises(AssertionError, match="no coordinated stop"):
        recorded_stop(recording, model)


def test_a_recording_missing_one_positioner_is_rejected(model):
    recording = without(complete_recording(model), "positioner_3")
    with pytest.raises(AssertionError, match=r"no executed reference of \['positioner_3'\] while following"):
        assert_reference_within_limits(recording, model)
    with pytest.raises(AssertionError, match=r"no joint_states of \['positioner_3'\]"):
        recorded_stop(recording, model)
    # unless its driver is the one that was lost: then the others are judged
    recording = complete_recording(model)
    recording.joint_time["positioner_3"] = recording.joint_time["positioner_3"][: int(STOP * 1e9) // PERIOD_NS]
    assert recorded_stop(recording, model, lost=("positioner_3",)).at_rest == (
        "positioner_1",
        "positioner_2",
        "positioner_4",
    )


def test_a_recording_that_ends_at_the_stop_is_rejected_and_its_figures_are_missing_not_zero(model):
    cut = cut_at_the_stop(complete_recording(model))
    metrics = stop_metrics(cut, model)
    assert metrics.at_rest == () and metrics.standstill_after is None and metrics.peak_internal_force is None
    with pytest.raises(AssertionError, match="no joint_states of"):
        recorded_stop(cut, model)
    with pytest.raises(AssertionError, match="after the stop"):
        assert_reference_within_limits(cut, model)


def test_a_recording_whose_axes_never_rest_is_rejected(model):
    recording = complete_recording(model)
    for name in recording.joint_velocity:
        recording.joint_velocity[name] = np.full((COUNT, 3), 1e-3).tolist()
    with pytest.raises(AssertionError, match="never at rest"):
        recorded_stop(recording, model)
