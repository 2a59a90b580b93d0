"""Assertions on recorded bags shared by the system tests."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from scipy.spatial.transform import Rotation

from merging_bringup.report import StopMetrics, executed_plan, planned_axis_values, reference_peaks, stop_metrics
from merging_core.dynamics import axis_forces


def assert_strict_mcap(bag: Path) -> None:
    """The bag's MCAP passes pymcap-cli doctor (a reader independent of the mcap package) with no error or warning,
    and every chunk's CRC checks."""
    mcap_path = next(bag.glob("*.mcap"))
    doctor = Path(sys.executable).parent / "pymcap-cli"
    run = subprocess.run(
        [str(doctor), "doctor", "--format", "jsonl", str(mcap_path)], capture_output=True, text=True, timeout=120
    )
    records = [json.loads(line) for line in run.stdout.splitlines() if line.startswith("{")]
    findings = [r for r in records if r["type"] == "finding" and r["severity"] in ("error", "warning")]
    summary = [r for r in records if r["type"] == "summary"]
    assert run.returncode == 0 and not findings and summary and summary[0]["complete"], run.stdout + run.stderr
    with mcap_path.open("rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        count = sum(1 for _ in reader.iter_messages())
    assert count == summary[0]["messages"] == reader.get_summary().statistics.message_count


def assert_reference_within_limits(recording, model, lost: tuple[str, ...] = ()):
    """What the drivers executed, read back from the bag: v, a, jerk within the motion limits while following and
    a, jerk within the e-stop limits while stopping, 1e-6 relative. Every positioner's reference must be there while
    following, and with a stop every positioner's but those whose driver was lost (killed) while stopping."""
    peaks = reference_peaks(recording, model)
    names = [p.name for p in model.positioners]
    missing = sorted(set(names) - set(peaks.following))
    assert not missing, f"no executed reference of {missing} while following: {peaks}"
    if recording.path_stops:
        missing = sorted(set(names) - set(lost) - set(peaks.stopping))
        assert not missing, f"no executed reference of {missing} after the stop: {peaks}"
    for name in ("velocity", "acceleration", "jerk", "stop_acceleration", "stop_jerk"):
        assert getattr(peaks, name) <= 1.0 + 1e-6, peaks


def recorded_stop(recording, model, lost: tuple[str, ...] = ()) -> StopMetrics:
    """The recording's first coordinated stop, complete: every positioner but the lost ones (a killed driver)
    reported after the ramp start and came to rest, and forces were recorded after it."""
    stop = stop_metrics(recording, model)
    assert stop is not None, "no coordinated stop in the recording"
    missing = sorted({p.name for p in model.positioners} - set(lost) - set(stop.at_rest))
    assert not missing, f"no joint_states of {missing} after the stop's ramp start: {stop}"
    assert stop.standstill_after is not None and np.isfinite(stop.standstill_after), f"never at rest: {stop}"
    assert stop.peak_internal_force is not None and stop.peak_force_ratio is not None, f"no forces after: {stop}"
    return stop


def peak_internal_force(recording, stop=None, settle: float = 0.5) -> float:
    """N: the largest internal force recorded, up to settle s after the stop's standstill when there is a stop (a
    simulation silenced by SIGSTOP resumes at shutdown, after its drivers are gone, and catches up what it missed:
    that is not the merge)."""
    forces = np.abs(np.array(recording.internal_force)).max(axis=1)
    if stop is not None:
        forces = forces[np.array(recording.force_time) <= stop.time + stop.standstill_after + settle]
    return float(forces.max())


def newton_residual(recording, model, window: float = 0.1) -> float:
    """N: the largest difference, over windows of about `window` s, between the mean of the recorded sum of the
    ball-joint forces and m (a - g) of the recorded part motion. Each force message is the mean over the interval
    that ends at its stamp (the pose's stamp): position differences give the mean velocity of each interval, their
    change between intervals a and b the mean acceleration between the intervals' middles, against the force
    weighted over the same span."""
    forces = dict(zip(recording.force_time, np.array(recording.joint_force_sum), strict=True))
    both = [k for k, t in enumerate(recording.part_time) if t in forces]  # the recorder subscribed in turn
    times = np.array(recording.part_time)[both[0] : both[-1] + 1]
    positions = np.array(recording.part_position)[both[0] : both[-1] + 1]
    force = np.array([forces[t] for t in times[1:]])  # per interval (times[k], times[k+1]]
    durations = np.diff(times)
    velocity = np.diff(positions, axis=0) / durations[:, None]
    middle = times[:-1] + durations / 2
    steps = max(1, round(window / np.median(durations)))
    worst = 0.0
    for a in range(0, len(durations) - steps, steps):
        b = a + steps
        weights = durations[a : b + 1].copy()
        weights[0] /= 2
        weights[-1] /= 2
        mean_force = (force[a : b + 1] * weights[:, None]).sum(axis=0) / weights.sum()
        acceleration = (velocity[b] - velocity[a]) / (middle[b] - middle[a])
        worst = max(worst, float(np.abs(mean_force - model.part_mass * (acceleration - model.gravity)).max()))
    return worst


def dynamic_force_deviation(recording, model) -> tuple[float, float]:
    """(largest deviation N, dynamic peak N) of the recorded axis forces' dynamic part from the planned one, while
    the plan accelerates: both less the static load at the recorded attitude (dynamics.axis_forces at rest); the
    plan's axis forces are the executed plan's efforts (report.planned_axis_values) averaged over each recorded force
    interval."""
    forces = dict(zip(recording.force_time, np.array(recording.axis_force), strict=True))
    both = [k for k, t in enumerate(recording.part_time) if t in forces]
    times = np.array(recording.part_time)[both]
    rotations = Rotation.from_quat(np.array(recording.part_quaternion)[both]).as_matrix()
    zero = np.zeros((len(times), 3))
    static = axis_forces(model, rotations, zero, zero, zero, np.zeros((len(times), 12)))
    recorded = np.array([forces[t] for t in times])
    # each recorded force is the mean over the interval that ends at its stamp: the plan's mean over the same interval
    # (1 ms samples), so that an interval the simulated cell caught up after a delay compares like with like
    begins = np.concatenate([[times[0] - 0.01], times[:-1]])
    event = executed_plan(recording)
    planned, accelerations = np.zeros((len(times), 12)), np.zeros((len(times), 12))
    for k, (begin, end) in enumerate(zip(begins, times, strict=True)):
        instants = np.linspace(begin, end, max(2, round((end - begin) / 1e-3) + 1))
        planned[k] = planned_axis_values(event, instants).mean(axis=0)
        accelerations[k] = np.abs(planned_axis_values(event, instants, "accelerations")).max(axis=0)
    accelerating = np.abs(accelerations).max(axis=1) > 1e-6
    planned_dynamic, recorded_dynamic = planned - static, recorded - static
    return float(np.abs(recorded_dynamic - planned_dynamic)[accelerating].max()), float(np.abs(planned_dynamic).max())


LIVE_TOPICS = {"/rosout", "/parameter_events"}  # a replay's recorder also hears the live nodes on these


def raw_messages(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    """topic -> (log time ns, CDR bytes) in log-time order."""
    messages = {}
    with next(bag.glob("*.mcap")).open("rb") as stream:
        for _, channel, message in make_reader(stream).iter_messages(log_time_order=True):
            messages.setdefault(channel.topic, []).append((message.log_time, message.data))
    return messages


def replay_deviation(original: dict, replayed: dict, topics) -> np.ndarray:
    """s: how far each replayed message's log time is from its recorded one, less the replay's median offset."""
    offsets = []
    for topic in sorted(topics):
        offsets += [new - old for (new, _), (old, _) in zip(replayed[topic], original[topic], strict=True)]
    return np.abs(np.array(offsets) - np.median(offsets)) * 1e-9
