"""The cell as the panel draws it, in the world frame (REP 103: x forward, y left, z up) and in mm: each
positioner's stroke box, its ball joint where its axes hold it, the force on the part at that ball joint (N, world
axes) and the load of its most loaded axis against that axis's force limit."""

from __future__ import annotations

from enum import StrEnum

import numpy as np

from merging_core.system_model import SystemModel

LOAD_HIGH = 0.8  # of an axis's force limit: from here the arrow needs the operator's attention
LOAD_OVER = 1.0  # the force limit itself


class Load(StrEnum):
    """How an arrow is drawn (ISA-101: grey while normal; colour only where the operator must look)."""

    NORMAL = "normal"
    HIGH = "high"
    OVER = "over"


def load_of(ratio: float) -> Load:
    """The load level of |axis force| / force limit."""
    if ratio > LOAD_OVER:
        return Load.OVER
    return Load.HIGH if ratio >= LOAD_HIGH else Load.NORMAL


def cell_drawing(
    model: SystemModel,
    axis_positions: list[np.ndarray | None],
    ball_joint_forces: np.ndarray | None,
    axis_forces: np.ndarray | None,
) -> dict:
    """JSON-ready drawing: per positioner its stroke box and base (mm, world), its ball joint (mm, world; None until
    its joint states arrive), the force on the part there (N, world; None before the first BallJointForces) and
    the load of its most loaded axis. axis_positions: per positioner its (3,) axis positions, m, or None;
    ball_joint_forces: (4, 3) N; axis_forces: (12,) N in joint_names order."""
    f_max = model.axis_limit("f_max")
    positioners = []
    for index, (positioner, base) in enumerate(zip(model.positioners, model.axis_bases, strict=True)):
        low, high = positioner.stroke
        entry = {
            "name": positioner.name,
            "base_mm": (base * 1e3).tolist(),
            "stroke_box_mm": [((base + low) * 1e3).tolist(), ((base + high) * 1e3).tolist()],
            "ball_joint_mm": None,
            "force_n": None,
            "load_ratio": None,
            "load": None,
        }
        if axis_positions[index] is not None:
            entry["ball_joint_mm"] = ((base + np.asarray(axis_positions[index], dtype=float)) * 1e3).tolist()
        if ball_joint_forces is not None and axis_forces is not None:
            columns = slice(3 * index, 3 * index + 3)
            ratio = float(np.max(np.abs(axis_forces[columns]) / f_max[columns]))
            entry.update(force_n=np.asarray(ball_joint_forces[index], dtype=float).tolist(), load_ratio=ratio)
            entry["load"] = load_of(ratio).value
        positioners.append(entry)
    return {"positioners": positioners, "force_limit_n": float(np.max(f_max))}
