"""merging-report: PNG plots and a markdown summary of a recorded merge, from the bag alone.

Pose error over time, axis positions and velocities against their limits, ball-joint (axis) forces planned vs
simulated, internal force, and the merge's timeline. Writes <bag>/report.md and <bag>/*.png.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from scipy.spatial.transform import Rotation

from merging_core.goal_tolerance import GoalTolerance
from merging_core.path_stop import minimum_stop_time
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_ros.conversions import pose_from_msg, seconds
from merging_ros.diagnostics import LEVEL_NAMES

from .bag_reader import BagError, MergeRecording, checked_mcap_file, read_recording
from .can_log import BusTraffic, read_can_logs

STEADY_MARGIN = 0.5  # s trimmed from both ends of each phase for the "steady motion" comparison


def executed_plan(recording: MergeRecording):
    """The last PlanMergeEvent that was executed successfully, or None."""
    executed = [e for e in recording.plan_events if e.plan.success and e.request.execute]
    return executed[-1] if executed else None


def planned_axis_values(event, times: np.ndarray, field: str = "effort") -> np.ndarray:
    """(n, 12) a field of the planned trajectory points (effort: the axis forces N; accelerations m/s^2),
    interpolated linearly at absolute times (s), as joint_trajectory_controller does for efforts."""
    start = seconds(event.plan.start_time)
    columns = []
    for trajectory in event.plan.trajectories:
        point_times = np.array([seconds(p.time_from_start) for p in trajectory.points]) + start
        values = np.array([list(getattr(p, field)) for p in trajectory.points])
        columns += [np.interp(times, point_times, values[:, k]) for k in range(3)]
    return np.column_stack(columns)


STANDSTILL_VELOCITY = 1e-4  # m/s: 1 % of the axis speed limit
RESTING_REFERENCE = 1e-9  # m/s: a reference this slow is at rest


@dataclass(frozen=True)
class StopMetrics:
    """The first coordinated stop of a recording: when, who, why, and how the cell came to rest. A figure whose data
    the recording lacks is None (nothing recorded after the ramp start), never a zero."""

    time: float  # s since the epoch: the common start of the stop's ramp
    origin: str
    reason: str
    at_rest: tuple[str, ...]  # positioners with joint_states after the ramp start: the standstill is judged on them
    standstill_after: float | None  # s from the ramp start until every judged axis is below STANDSTILL_VELOCITY
    peak_internal_force: float | None  # N, from the ramp start to the end of the recording
    peak_force_ratio: float | None  # max |axis force| / limit from the ramp start on


def stop_metrics(recording: MergeRecording, model) -> StopMetrics | None:
    """The first stop's figures, or None without a stop. A positioner whose joint_states end before the ramp start
    (its driver gone) is left out of at_rest; one that never comes to rest makes the standstill inf."""
    if not recording.path_stops:
        return None
    stamp, origin, reason = recording.path_stops[0]
    standstill, at_rest = None, []
    for name in sorted(recording.joint_time):
        times = np.array(recording.joint_time[name])
        speeds = np.abs(np.array(recording.joint_velocity[name])).max(axis=1)
        after = times >= stamp
        if not after.any():
            continue
        at_rest.append(name)
        still = after & (speeds < STANDSTILL_VELOCITY)
        standstill = max(standstill or 0.0, float(times[still][0] - stamp) if still.any() else float("inf"))
    after = np.array(recording.force_time) >= stamp
    internal = np.abs(np.array(recording.internal_force))[after]
    forces = np.abs(np.array(recording.axis_force))[after] / model.axis_limit("f_max")
    return StopMetrics(
        stamp,
        origin,
        reason,
        tuple(at_rest),
        standstill,
        float(internal.max()) if internal.size else None,
        float(forces.max()) if forces.size else None,
    )


@dataclass(frozen=True)
class ReferencePeaks:
    """Peaks of the references the drivers executed (controller_state), as ratios to their limits: while
    following (before the first stop's ramp) against v, a, jerk; while stopping against a_stop, j_stop. Jerk is the
    finite difference of consecutive reference accelerations (their mean jerk, a lower bound of the peak). following
    and stopping name the positioners whose references were judged in each (two samples at least); a peak of a
    part nobody was judged in is 0 and says nothing."""

    velocity: float
    acceleration: float
    jerk: float
    stop_acceleration: float
    stop_jerk: float
    following: tuple[str, ...]
    stopping: tuple[str, ...]


def reference_peaks(recording: MergeRecording, model) -> ReferencePeaks:
    stop_ns = min((round(stop[0] * 1e9) for stop in recording.path_stops), default=None)
    peaks = dict.fromkeys(("velocity", "acceleration", "jerk", "stop_acceleration", "stop_jerk"), 0.0)
    judged = {"following": [], "stopping": []}
    limits = {name: model.axis_limit(name).reshape(-1, 3) for name in ("v_max", "a_max", "j_max", "a_stop", "j_stop")}
    names = [p.name for p in model.positioners]
    for name, stamps in sorted(recording.reference_time_ns.items()):
        index = names.index(name)
        times = np.array(stamps, dtype=np.int64)
        velocity = np.abs(np.array(recording.reference_velocity[name]))
        acceleration = np.array(recording.reference_acceleration[name])
        jerk = np.abs(np.diff(acceleration, axis=0)) / (np.diff(times)[:, None] * 1e-9)
        following = times < stop_ns if stop_ns is not None else np.ones(len(times), dtype=bool)
        following_steps = following[1:]  # steps that end before the ramp starts
        for part, steps in (("following", following_steps), ("stopping", ~following_steps)):
            if steps.any():
                judged[part].append(name)
        for key, values, mask, limit in (
            ("velocity", velocity, np.ones(len(times), dtype=bool), "v_max"),
            ("acceleration", np.abs(acceleration), following, "a_max"),
            ("jerk", jerk, following_steps, "j_max"),
            ("stop_acceleration", np.abs(acceleration), ~following, "a_stop"),
            ("stop_jerk", jerk, ~following_steps, "j_stop"),
        ):
            if mask.any():
                peaks[key] = max(peaks[key], float((values[mask] / limits[limit][index]).max()))
    return ReferencePeaks(**peaks, following=tuple(judged["following"]), stopping=tuple(judged["stopping"]))


@dataclass(frozen=True)
class StopAxis:
    """One axis in a coordinated stop, from its executed reference (controller_state)."""

    joint: str
    velocity: float  # m/s at the ramp start
    minimum_stop: float  # s: its own shortest stop within a_stop and j_stop from its state at the ramp start
    peak_acceleration: float  # |a| / a_stop from the ramp start on
    peak_jerk: float  # |jerk| / j_stop from the ramp start on (finite differences of the accelerations)
    standstill: float  # s from the ramp start until its reference is at rest


def stop_axes(recording: MergeRecording, model) -> list[StopAxis]:
    """Every recorded axis in the first coordinated stop; empty without a stop."""
    if not recording.path_stops:
        return []
    ramp_ns = round(recording.path_stops[0][0] * 1e9)
    a_stop, j_stop = model.axis_limit("a_stop"), model.axis_limit("j_stop")
    axes = []
    for name, stamps in sorted(recording.reference_time_ns.items()):
        positioner = next(p for p in model.positioners if p.name == name)
        times = np.array(stamps, dtype=np.int64)
        velocity, acceleration = (
            np.array(recording.reference_velocity[name]),
            np.array(recording.reference_acceleration[name]),
        )
        before, after = times < ramp_ns, times >= ramp_ns
        if not before.any() or not after.any():
            continue
        jerk = np.abs(np.diff(acceleration, axis=0)) / (np.diff(times)[:, None] * 1e-9)
        at = np.flatnonzero(before)[-1]
        lead = (ramp_ns - times[at]) * 1e-9
        for k, joint in enumerate(positioner.joint_names):
            limit = model.joint_names.index(joint)
            v0 = velocity[at, k] + acceleration[at, k] * lead  # at the ramp start
            axes.append(
                StopAxis(
                    joint,
                    float(v0),
                    minimum_stop_time(v0, acceleration[at, k], a_stop[limit], j_stop[limit]),
                    float(np.abs(acceleration[after, k]).max() / a_stop[limit]),
                    float(jerk[after[1:], k].max() / j_stop[limit]),
                    rest_time(times[after], velocity[after, k], acceleration[after, k], ramp_ns),
                )
            )
    return axes


def rest_time(times_ns: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray, ramp_ns: int) -> float:
    """s from ramp_ns until a reference sampled at times_ns comes to rest: from its last moving sample, the time
    2|v|/|a| its velocity takes to vanish in a ramp's final phase (v = j r^2 / 2, a = -j r, exact there), at most
    the interval to the first resting sample (the references come at the driver's loop rate); inf if never."""
    resting = np.abs(velocity) < RESTING_REFERENCE
    if not resting.any():
        return float("inf")
    first = int(np.argmax(resting))
    if first == 0:
        return float((times_ns[0] - ramp_ns) * 1e-9)
    last = first - 1
    interval = (times_ns[first] - times_ns[last]) * 1e-9
    braking = velocity[last] * acceleration[last] < 0.0
    remaining = min(2.0 * abs(velocity[last] / acceleration[last]), interval) if braking else interval
    return float((times_ns[last] - ramp_ns) * 1e-9 + remaining)


def lost_messages(recording: MergeRecording) -> dict[str, int]:
    """Sequence-number gaps per topic that carries one."""
    return {topic: int(values[-1] - values[0] + 1 - len(values)) for topic, values in recording.sequences.items()}


@dataclass(frozen=True)
class ReportContext:
    """What every section of a report reads: the cell, the recording, the executed plan's event (or None), the
    motion start t0 (s), and the first coordinated stop (or None)."""

    model: object
    recording: MergeRecording
    event: object
    t0: float
    stop: StopMetrics | None


def write_report(bag: Path, config: str | None = None, namespace: str = "/") -> Path:
    """report.md and its PNG plots next to the bag, from the bag alone (and the cell's YAML)."""
    bag = Path(bag)
    model = load_model(config or default_model_path())
    recording = read_recording(bag, namespace)
    event = executed_plan(recording)
    t0 = seconds(event.plan.start_time) if event else (recording.part_time[0] if recording.part_time else 0.0)
    context = ReportContext(model, recording, event, t0, stop_metrics(recording, model))
    lines = [f"# Merge report: {bag.name}", "", *_timeline(context), *_stop_section(context)]
    figures = []
    for section in (_pose_section, _axes_section, _forces_section):
        section_lines, section_figures = section(context)
        lines += section_lines
        figures += section_figures
    lines += [*_reference_section(context), *_supervision_section(context), *_diagnostics_section(context)]
    lines += _alignment_section(context)
    lines += _topics_section(context)
    lines += _can_section(read_can_logs(bag))
    for file_name, figure, caption in figures:
        figure.tight_layout()
        figure.savefig(bag / file_name, dpi=90)
        plt.close(figure)
        lines += [f"## {caption}", "", f"![{caption}]({file_name})", ""]
    report = bag / "report.md"
    report.write_text("\n".join(lines))
    return report


def _timeline(c: ReportContext) -> list[str]:
    """The plan's answers, the planned phases and the stop, in s from the motion start."""
    lines = []
    lines += ["## Timeline", "", "| time s (from motion start) | event |", "|---|---|"]
    for e in c.recording.plan_events:
        lines.append(f"| {seconds(e.header.stamp) - c.t0:.3f} | /plan_merge answered: {e.plan.message} |")
    if c.event:
        align, dock = c.event.plan.alignment_duration, c.event.plan.docking_duration
        lines += ["| 0.000 | motion starts (common start of all 4 trajectories) |"]
        planned = [(align, "standoff reached")] + ([(align + dock, "docked at the target")] if dock > 0 else [])
        lines += [f"| {t:.3f} | {text} |" for t, text in planned if c.stop is None or c.t0 + t < c.stop.time]
    if c.stop is not None:
        lines.append(f"| {c.stop.time - c.t0:.3f} | COORDINATED STOP by {c.stop.origin}: {c.stop.reason} |")
        if c.stop.standstill_after is not None:
            rest = c.stop.time + c.stop.standstill_after - c.t0
            lines.append(f"| {rest:.3f} | axes of {', '.join(c.stop.at_rest)} at standstill |")
    lines.append("")
    return lines


def _stop_section(c: ReportContext) -> list[str]:
    """The coordinated stop's figures."""
    lines = []
    if c.stop is not None:
        lines += [
            "## Coordinated stop",
            "",
            f"- ramp start to standstill (every axis below {STANDSTILL_VELOCITY * 1e3:.1f} mm/s): "
            + _figure(c.stop.standstill_after, 1e3, "ms", ".0f")
            + (f" ({', '.join(c.stop.at_rest)})" if c.stop.at_rest else ""),
            "- peak internal force from detection on: " + _figure(c.stop.peak_internal_force, 1.0, "N", ".0f"),
            "- peak axis force from detection on: " + _figure(c.stop.peak_force_ratio, 100.0, "% of its limit", ".1f"),
            "",
        ]
        axes = stop_axes(c.recording, c.model)
        if axes:
            standstill = max(axis.standstill for axis in axes)
            shortest = max(axis.minimum_stop for axis in axes)
            lines += [
                f"- executed references at rest {standstill * 1e3:.0f} ms after the ramp start; the shortest stop "
                f"any one axis allows from its state then is {shortest * 1e3:.0f} ms (a lower bound for the "
                f"path-consistent stop): ratio {standstill / shortest:.3f}"
                if shortest > 0.0
                else "",
                "",
                "| axis | v at ramp start mm/s | its shortest stop ms | peak a / a_stop | peak jerk / j_stop | at rest ms |",
                "|---|---|---|---|---|---|",
            ]
            lines += [
                f"| {a.joint} | {a.velocity * 1e3:.3f} | {a.minimum_stop * 1e3:.0f} | {a.peak_acceleration:.4f} | "
                f"{a.peak_jerk:.4f} | {a.standstill * 1e3:.0f} |"
                for a in axes
            ]
            lines.append("")

    return lines


def _figure(value: float | None, scale: float, unit: str, spec: str) -> str:
    """A figure of the report with its unit, or what is missing when the recording has no data for it."""
    return "not recorded (no data after the ramp start)" if value is None else f"{value * scale:{spec}} {unit}"


def _pose_section(c: ReportContext) -> tuple[list[str], list]:
    """The part's pose error to the target, and the result."""
    lines, figures = [], []
    if c.recording.part_time and c.event:
        target = c.event.request.target_pose
        target_position = np.array([target.position.x, target.position.y, target.position.z])
        target_rotation = Rotation.from_quat(
            [target.orientation.x, target.orientation.y, target.orientation.z, target.orientation.w]
        )
        t = np.array(c.recording.part_time) - c.t0
        position_error = np.linalg.norm(np.array(c.recording.part_position) - target_position, axis=1)
        angle_error = (Rotation.from_quat(c.recording.part_quaternion).inv() * target_rotation).magnitude()
        figure, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
        top.semilogy(t, np.maximum(position_error * 1e3, 1e-6))
        tolerance = GoalTolerance()
        top.axhline(tolerance.position * 1e3, color="r", ls="--", label=f"{tolerance.position * 1e3:g} mm")
        top.set_ylabel("position error mm")
        top.legend()
        bottom.semilogy(t, np.maximum(np.degrees(angle_error), 1e-8))
        tolerance_deg = np.degrees(tolerance.orientation)
        bottom.axhline(tolerance_deg, color="r", ls="--", label=f"{tolerance_deg:g} deg")
        bottom.set_ylabel("attitude error deg")
        bottom.set_xlabel("time s from motion start")
        bottom.legend()
        figures.append(("pose_error.png", figure, "Part pose error to the target"))
        lines += [
            "## Result",
            "",
            f"- final position error: {position_error[-1] * 1e3:.4f} mm (goal tolerance {tolerance.position * 1e3:g} mm)",
            f"- final attitude error: {np.degrees(angle_error[-1]):.6f} deg (goal tolerance {tolerance_deg:g} deg)",
        ]

    return lines, figures


def _axes_section(c: ReportContext) -> tuple[list[str], list]:
    """Axis positions and velocities."""
    lines, figures = [], []
    if c.recording.joint_time:
        v_max = c.model.axis_limit("v_max")
        figure, axes = plt.subplots(2, 1, sharex=True, figsize=(9, 7))
        for positioner in c.model.positioners:
            if positioner.name not in c.recording.joint_time:
                continue
            t = np.array(c.recording.joint_time[positioner.name]) - c.t0
            positions = np.array(c.recording.joint_position[positioner.name])
            velocities = np.array(c.recording.joint_velocity[positioner.name])
            for k, joint in enumerate(positioner.joint_names):
                axes[0].plot(t, positions[:, k] * 1e3, label=joint)
                axes[1].plot(t, velocities[:, k] * 1e3)
        axes[1].axhline(v_max.max() * 1e3, color="r", ls="--", label="v_max")
        axes[1].axhline(-v_max.max() * 1e3, color="r", ls="--")
        axes[0].set_ylabel("axis position mm")
        axes[1].set_ylabel("axis velocity mm/s")
        axes[1].set_xlabel("time s from motion start")
        axes[0].legend(fontsize=6, ncol=4)
        axes[1].legend()
        figures.append(("axes.png", figure, "Axis positions and velocities (limits dashed)"))

    return lines, figures


def _forces_section(c: ReportContext) -> tuple[list[str], list]:
    """Simulated against planned axis forces, and the internal force."""
    lines, figures = [], []
    if c.recording.force_time and c.event:
        times = np.array(c.recording.force_time)
        simulated = np.array(c.recording.axis_force)
        planned = planned_axis_values(c.event, times)
        internal = np.abs(np.array(c.recording.internal_force)).max(axis=1)
        t = times - c.t0
        figure, axes = plt.subplots(3, 1, sharex=True, figsize=(9, 9))
        for k, name in enumerate(c.model.joint_names):
            if name.endswith("_z"):
                axes[0].plot(t, simulated[:, k] / 1e3, label=f"{name} sim")
                axes[0].plot(t, planned[:, k] / 1e3, "--", label=f"{name} plan")
            else:
                axes[1].plot(t, simulated[:, k], label=f"{name} sim")
                axes[1].plot(t, planned[:, k], "--")
        axes[2].plot(t, internal)
        axes[0].set_ylabel("z axis force kN")
        axes[1].set_ylabel("x/y axis force N")
        axes[2].set_ylabel("peak internal force N")
        axes[2].set_xlabel("time s from motion start")
        axes[0].legend(fontsize=6, ncol=2)
        figures.append(("forces.png", figure, "Axis forces, simulated vs planned, and internal force"))
        static_load = c.model.part_mass * abs(c.model.gravity[2]) / 4.0
        steady = np.zeros(len(t), dtype=bool)
        phase_start = 0.0
        for phase in (c.event.plan.alignment_duration, c.event.plan.docking_duration):
            if phase > 2 * STEADY_MARGIN:
                steady |= (t >= phase_start + STEADY_MARGIN) & (t <= phase_start + phase - STEADY_MARGIN)
            phase_start += phase
        if steady.any():
            deviation = np.abs(simulated[steady] - planned[steady]).max()
            lines.append(
                f"- simulated vs planned axis forces in steady motion: max deviation {deviation:.1f} N = "
                f"{deviation / static_load * 100:.2f} % of the static load {static_load:.0f} N (target 2 %)"
            )
        lines.append(f"- peak internal force: {internal.max():.1f} N")
    return lines, figures


def _reference_section(c: ReportContext) -> list[str]:
    """Peaks of the executed references against their limits."""
    lines = []
    if c.recording.reference_time_ns:
        peaks = reference_peaks(c.recording, c.model)
        lines += [
            "",
            "## Executed reference",
            "",
            "Peaks of the references the drivers executed (controller_state; jerk from consecutive accelerations), "
            "as fractions of their limits:",
            "",
            "| | velocity / v_max | acceleration / a_max | jerk / j_max | acceleration / a_stop | jerk / j_stop |",
            "|---|---|---|---|---|---|",
            f"| peak | {peaks.velocity:.6f} | {peaks.acceleration:.6f} | {peaks.jerk:.6f} | "
            f"{peaks.stop_acceleration:.6f} | {peaks.stop_jerk:.6f} |",
            "",
            f"Judged while following: {', '.join(peaks.following) or 'none'}; while stopping: "
            f"{', '.join(peaks.stopping) or 'none'}.",
        ]
    return lines


def _supervision_section(c: ReportContext) -> list[str]:
    """The drivers' longest silences while following."""
    lines = []
    if c.recording.following_silence:
        lines += [
            "",
            "## Supervision margin",
            "",
            "Longest silence of a watched signal (peer heartbeats, its drive feed) a driver saw while following, "
            "counted on its own running time; a silence above the cell's heartbeat timeout "
            f"({c.model.supervision.heartbeat_timeout * 1e3:g} ms) stops. The movement authority's lead: how far "
            "ahead of each grant its drives may go before they must stand still.",
            "",
            "| driver | longest silence ms | loops following | authority lead ms (shortest, longest) |",
            "|---|---|---|---|",
        ]
        for name, values in sorted(c.recording.following_silence.items()):
            leads = c.recording.authority_lead.get(name, [])
            lead = f"{min(leads) * 1e3:.0f}, {max(leads) * 1e3:.0f}" if leads else "none"
            lines.append(f"| {name} | {max(values) * 1e3:.1f} | {len(values)} | {lead} |")
    return lines


def _alignment_section(c: ReportContext) -> list[str]:
    """Each move of a measured merge: what the estimator measured after it against the ground truth (the
    simulation's part pose at the measurement's stamp), and the error's size in the estimate's own sigma."""
    iterations = c.recording.alignment_iterations
    if not iterations or not c.recording.part_time:
        return []
    times = np.array(c.recording.part_time)
    lines = [
        "## Measured alignment",
        "",
        "Each move, then the part measured by the laser tracker (pose estimator) against the ground truth of the "
        "simulation (/part/pose at the measurement's time), which the measured mode never reads.",
        "",
        "| move | correction mm | measured error mm / deg | ground truth error mm / deg | estimate - truth um "
        "| in sigma | sigma um | targets (rejected) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for record in iterations:
        estimate = record.measured
        k = int(np.argmin(np.abs(times - seconds(record.header.stamp))))
        truth = Pose(np.array(c.recording.part_position[k]), Rotation.from_quat(c.recording.part_quaternion[k]))
        target = pose_from_msg(record.target, "target")
        measured = pose_from_msg(estimate.pose.pose, "measured pose")
        truth_error, truth_angle = truth.distance_to(target)
        difference = measured.distance_to(truth)[0]
        rejected = f" ({', '.join(estimate.rejected)})" if estimate.rejected else ""
        lines.append(
            f"| {record.iteration} | {record.correction * 1e3:.4f} | {record.position_error * 1e3:.4f} / "
            f"{np.degrees(record.orientation_error):.5f} | {truth_error * 1e3:.4f} / {np.degrees(truth_angle):.5f} | "
            f"{difference * 1e6:.1f} | {difference / max(estimate.position_sigma, 1e-12):.2f} | "
            f"{estimate.position_sigma * 1e6:.1f} | {len(estimate.targets)}{rejected} |"
        )
    return [*lines, ""]


def _diagnostics_section(c: ReportContext) -> list[str]:
    """The worst /diagnostics level of each component, when and why, and its last."""
    if not c.recording.diagnostics:
        return []
    lines = [
        "",
        "## Diagnostics",
        "",
        "| component | hardware | worst level | at s | message | last level |",
        "|---|---|---|---|---|---|",
    ]
    for name, entries in sorted(c.recording.diagnostics.items()):
        stamp, level, message, hardware = max(entries, key=lambda entry: (entry[1], -entry[0]))
        last = LEVEL_NAMES[entries[-1][1]]
        cell = message.replace("|", "\\|")
        lines.append(f"| {name} | {hardware} | {LEVEL_NAMES[level]} | {stamp - c.t0:.3f} | {cell} | {last} |")
    return lines


def _topics_section(c: ReportContext) -> list[str]:
    """Recorded topics and lost messages."""
    lines = []
    lost = lost_messages(c.recording)
    lines += ["", "## Recorded topics", "", "| topic | messages | lost (sequence gaps) |", "|---|---|---|"]
    lines += [
        f"| {topic} | {count} | {lost.get(topic, '')} |" for topic, count in sorted(c.recording.message_counts.items())
    ]
    lines.append("")
    return lines


def _can_section(buses: list[BusTraffic]) -> list[str]:
    """cia402 runs: what each CAN bus carried (its candump log in can/)."""
    if not buses:
        return []
    lines = [
        "## CAN buses",
        "",
        "From the candump logs in can/ (python-can's reader): frames per second over the log, SYNCs and the longest "
        "gap between them, PDO frames, heartbeats per node, SDO frames (configuration and trajectory tables), "
        "emergencies.",
        "",
        "| bus | frames | frames/s | SYNC | longest SYNC gap ms | PDO frames | heartbeats (node: count) | SDO | EMCY |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for bus in buses:
        beats = " ".join(f"{node}: {count}" for node, count in sorted(bus.heartbeats.items()))
        emergencies = (
            " ".join(f"{node}: 0x{code:04X} at {t - bus.first:.2f} s" for t, node, code in bus.emergencies) or "none"
        )
        lines.append(
            f"| {bus.name} | {bus.frames} | {bus.frame_rate:.0f} | {bus.syncs} | {bus.longest_sync_gap * 1e3:.0f} | "
            f"{sum(bus.pdos.values())} | {beats} | {bus.sdo_frames} | {emergencies} |"
        )
    return [*lines, ""]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="merging-report", description=__doc__)
    parser.add_argument("bag", type=Path, help="bag directory (with metadata.yaml) or .mcap file")
    parser.add_argument("--config", help="system YAML (default: the shipped fuselage_section.yaml)")
    parser.add_argument("--namespace", default="/", help="the cell's namespace in the bag (default /)")
    args = parser.parse_args(argv)
    try:
        checked_mcap_file(args.bag)
        print(write_report(args.bag if args.bag.is_dir() else args.bag.parent, args.config, args.namespace))
    except BagError as error:
        print(f"merging-report: {error}; nothing written", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
