"""Axis forces along a path as functions of its time scaling: F(s) = static + accel s_ddot + velocity s_dot^2
(each (n, 12) N at n path samples), and the bounds that hold between the samples."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dynamics import axis_forces
from .errors import ErrorCode, PlanningError
from .geodesic_path import GeodesicPath
from .system_model import SystemModel


@dataclass(frozen=True)
class ForceTerms:
    """Axis forces along a path, F = static + accel * s_ddot + velocity * s_dot^2, each (n, 12) N."""

    static: np.ndarray
    accel: np.ndarray
    velocity: np.ndarray


def force_terms(model: SystemModel, path: GeodesicPath, s: np.ndarray) -> ForceTerms:
    rotations = path.rotation_matrices(s)
    d = path.axis_derivatives(s, rotations)
    direction = path.angular_velocity_direction(rotations)
    zeros = np.zeros_like(direction)
    n = len(s)
    return ForceTerms(
        static=axis_forces(model, rotations, zeros, zeros, zeros, np.zeros((n, 12))),
        accel=axis_forces(
            model, rotations, np.tile(path.translation, (n, 1)), zeros, direction, d.first, gravity=False
        ),
        velocity=axis_forces(model, rotations, zeros, direction, zeros, d.second, gravity=False),
    )


def check_static_forces(model: SystemModel, static: np.ndarray, limits: np.ndarray) -> None:
    ratio = np.abs(static) / limits
    worst_sample, worst_axis = np.unravel_index(np.argmax(ratio), ratio.shape)
    if ratio[worst_sample, worst_axis] >= 1.0:
        raise PlanningError(
            ErrorCode.INFEASIBLE_LIMITS,
            f"{model.joint_names[worst_axis]}: static load {abs(static[worst_sample, worst_axis]):.1f} N "
            f"reaches its force limit {limits[worst_axis]:.1f} N; no motion can respect it",
        )


def bound_between_neighbours(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n - 1, 12) lower and upper bounds of values (n, 12 samples) over each interval between neighbours: the
    interval's extreme sample extended by its step (twice what a function with that slope can add between them)."""
    low, high = np.minimum(values[:-1], values[1:]), np.maximum(values[:-1], values[1:])
    step = high - low
    return low - step, high + step
