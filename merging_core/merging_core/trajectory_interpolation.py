"""The interpolation the axis drivers execute between trajectory points (joint_trajectory_controller's quintic
spline: position, velocity and acceleration continuous), batched, SI units. One home for the planner, which
verifies what the drivers will execute, and for the drivers, which execute it."""

from __future__ import annotations

import numpy as np


def quintic_hermite(p0, v0, a0, p1, v1, a1, duration, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity, acceleration and jerk at t in [0, duration] of the quintic through the end states
    (p, v, a) at 0 and duration; every argument broadcasts (duration and t: shape (n,) or scalars, states (n, k)).
    Scalar times stay Python floats: a driver's loop calls this every period."""
    if np.ndim(duration):
        h, t = np.asarray(duration, dtype=float)[..., None], np.asarray(t, dtype=float)[..., None]
    else:
        h, t = float(duration), float(t)
    h2 = h * h
    c3 = (20 * (p1 - p0) - (8 * v1 + 12 * v0) * h - (3 * a0 - a1) * h2) / (2 * h2 * h)
    c4 = (30 * (p0 - p1) + (14 * v1 + 16 * v0) * h + (3 * a0 - 2 * a1) * h2) / (2 * h2 * h2)
    c5 = (12 * (p1 - p0) - 6 * (v1 + v0) * h - (a0 - a1) * h2) / (2 * h2 * h2 * h)
    position = p0 + t * (v0 + t * (a0 / 2 + t * (c3 + t * (c4 + t * c5))))
    velocity = v0 + t * (a0 + t * (3 * c3 + t * (4 * c4 + t * 5 * c5)))
    acceleration = a0 + t * (6 * c3 + t * (12 * c4 + t * 20 * c5))
    jerk = 6 * c3 + t * (24 * c4 + t * 60 * c5)
    return position, velocity, acceleration, jerk


def sample_points(
    times: np.ndarray, positions: np.ndarray, velocities: np.ndarray, accelerations: np.ndarray, at: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(position, velocity, acceleration, jerk), each (m, k), at times at (m,) s of points at times (n,) s with
    states (n, k); piece k covers [times[k], times[k+1]) and the last point holds (at rest) after the end."""
    at = np.asarray(at, dtype=float)
    piece = np.clip(np.searchsorted(times, at, side="right") - 1, 0, len(times) - 2)
    start, end = piece, piece + 1
    local = np.clip(at - times[start], 0.0, None)
    result = quintic_hermite(
        positions[start],
        velocities[start],
        accelerations[start],
        positions[end],
        velocities[end],
        accelerations[end],
        times[end] - times[start],
        np.minimum(local, times[end] - times[start]),
    )
    after = at >= times[-1]
    if after.any():
        position, velocity, acceleration, jerk = result
        position[after] = positions[-1]
        velocity[after] = acceleration[after] = jerk[after] = 0.0
    return result
