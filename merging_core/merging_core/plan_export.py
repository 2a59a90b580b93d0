"""Plan output for people and scripts: CSV/JSON samples (SI) and a text summary (mm, deg labelled)."""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import TextIO

import numpy as np
import orjson

from .planner import VerifiedPlan

QUANTITIES = ("pos", "vel", "acc", "force")
EXPORT_CHUNK = 20_000  # rows sampled and written at once


def sample_header(verified: VerifiedPlan) -> list[str]:
    """t, then <joint>_pos, _vel, _acc, _force for every joint (SI)."""
    return ["t"] + [f"{joint}_{quantity}" for joint in verified.plan.model.joint_names for quantity in QUANTITIES]


def sample_rows(verified: VerifiedPlan) -> Iterator[np.ndarray]:
    """The plan at the verification times, EXPORT_CHUNK rows (n, 49) at a time: memory does not grow with the
    plan's length."""
    plan, report = verified.plan, verified.report
    times = np.unique(np.concatenate([plan.sample_times(report.sample_rate), report.points.time]))
    for first in range(0, len(times), EXPORT_CHUNK):
        samples = plan.sample(times[first : first + EXPORT_CHUNK])
        stacked = np.stack(
            [samples.axis_position, samples.axis_velocity, samples.axis_acceleration, samples.axis_force], -1
        )
        yield np.column_stack([samples.time, stacked.reshape(len(samples.time), -1)])


def _numbers(rows: np.ndarray) -> str:
    """rows (n, k) as one JSON array of arrays: orjson writes each double's shortest round-trip digits (those of
    Python's repr; exponents as e-6, not e-06), in C, ~10 x faster than repr row by row."""
    return orjson.dumps(rows, option=orjson.OPT_SERIALIZE_NUMPY).decode("ascii")


def write_csv(verified: VerifiedPlan, stream: TextIO) -> None:
    """The samples as CSV, every value as the shortest digits that read back as its double exactly."""
    stream.write(",".join(sample_header(verified)) + "\n")
    for rows in sample_rows(verified):
        stream.write(_numbers(rows)[2:-2].replace("],[", "\n") + "\n")


def write_json(verified: VerifiedPlan, stream: TextIO) -> None:
    """The summary (summary_dict) and the samples as {"columns": header, "rows": [[t, ...], ...]}, chunk by chunk."""
    document = summary_dict(verified)
    document["samples"] = {"columns": sample_header(verified), "rows": []}
    head, tail = json.dumps(document).rsplit("[]", 1)
    stream.write(head + "[")
    separator = ""
    for rows in sample_rows(verified):
        stream.write(separator + _numbers(rows)[1:-1])
        separator = ","
    stream.write("]" + tail)


def summary_dict(verified: VerifiedPlan) -> dict:
    plan, report, model = verified.plan, verified.report, verified.plan.model
    peaks = report.peaks
    limits = {name: model.axis_limit(name) for name in ("v_max", "a_max", "j_max", "f_max", "stroke_min", "stroke_max")}
    axes = {}
    for k, joint in enumerate(model.joint_names):
        axes[joint] = {
            "min_position": peaks.min_position[k],
            "max_position": peaks.max_position[k],
            "stroke": [limits["stroke_min"][k], limits["stroke_max"][k]],
            "peak_velocity": peaks.velocity[k],
            "velocity_limit": limits["v_max"][k],
            "peak_acceleration": peaks.acceleration[k],
            "acceleration_limit": limits["a_max"][k],
            "peak_jerk": peaks.jerk[k],
            "jerk_limit": limits["j_max"][k],
            "peak_force": peaks.force[k],
            "force_limit": limits["f_max"][k],
        }
    return {
        "profile": plan.profile,
        "duration": plan.duration,
        "alignment_duration": plan.phase_duration("align"),
        "docking_duration": plan.phase_duration("dock"),
        "verification": {
            "passed": True,
            "sample_rate": report.sample_rate,
            "samples": report.sample_count,
            "final_position_error": report.final_position_error,
            "final_orientation_error": report.final_orientation_error,
            "max_ball_joint_distance_error": report.max_distance_error,
        },
        "axes": {joint: {key: _plain(value) for key, value in fields.items()} for joint, fields in axes.items()},
    }


def _plain(value):
    return [float(v) for v in value] if isinstance(value, list) else float(value)


AXIS_TABLE_FIELDS = (
    "min_position",
    "max_position",
    "peak_velocity",
    "velocity_limit",
    "peak_acceleration",
    "acceleration_limit",
    "peak_jerk",
    "jerk_limit",
    "peak_force",
    "force_limit",
)


def axis_table(axes: dict[str, dict]) -> list[str]:
    """Lines of the per-axis peaks table (travel mm, v mm/s, a mm/s^2, jerk mm/s^3, force N; the margin in % of the
    nearest limit) from joint name -> {AXIS_TABLE_FIELDS: SI value} (summary_dict's axes, or a MergePlan's)."""
    lines = [
        f"{'axis':<16}{'travel mm':>20}{'v mm/s':>9}{'lim':>6}{'a mm/s2':>9}{'j mm/s3':>9}{'F N':>10}{'lim N':>8}{'margin':>8}",
    ]
    for joint, axis in axes.items():
        margin = min(
            1.0 - axis["peak_velocity"] / axis["velocity_limit"],
            1.0 - axis["peak_acceleration"] / axis["acceleration_limit"],
            1.0 - axis["peak_jerk"] / axis["jerk_limit"],
            1.0 - axis["peak_force"] / axis["force_limit"],
        )
        lines.append(
            f"{joint:<16}{axis['min_position'] * 1e3:>9.3f} ..{axis['max_position'] * 1e3:>8.3f}"
            f"{axis['peak_velocity'] * 1e3:>9.3f}{axis['velocity_limit'] * 1e3:>6.1f}"
            f"{axis['peak_acceleration'] * 1e3:>9.3f}{axis['peak_jerk'] * 1e3:>9.3f}"
            f"{axis['peak_force']:>10.1f}{axis['force_limit']:>8.0f}{margin * 100:>7.2f}%"
        )
    return lines


def summary_text(verified: VerifiedPlan) -> str:
    """Human-readable summary: durations, the axis table, the verification."""
    summary = summary_dict(verified)
    lines = [
        f"profile {summary['profile']}: duration {summary['duration']:.3f} s "
        f"(align {summary['alignment_duration']:.3f} s, dock {summary['docking_duration']:.3f} s)",
        *axis_table(summary["axes"]),
    ]
    verification = summary["verification"]
    lines.append(
        f"verification passed: {verification['samples']} samples at {verification['sample_rate']:.0f} Hz, "
        f"final pose error {verification['final_position_error']:.2e} m / {verification['final_orientation_error']:.2e} rad, "
        f"ball-joint distance error {verification['max_ball_joint_distance_error']:.2e} m"
    )
    return "\n".join(lines)
