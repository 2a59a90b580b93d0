"""The interpolation the axis drivers execute between trajectory points (joint_trajectory_controller's quintic
spline: position, velocity and acceleration continuous), batched, SI units. One home for the planner, which
verifies what the drivers will execute, and for the drivers, which execute it."""

from __future__ import annotations

import numpy as np


def quintic_coefficients(p0, v0, a0, p1, v1, a1, h) -> tuple:
    """(c3, c4, c5) of the quintic p0 + v0 t + a0 t^2 / 2 + c3 t^3 + c4 t^4 + c5 t^5 through the end states (p, v, a)
    at 0 and h (h broadcast against the states' last axis by the caller)."""
    h2 = h * h
    c3 = (20 * (p1 - p0) - (8 * v1 + 12 * v0) * h - (3 * a0 - a1) * h2) / (2 * h2 * h)
    c4 = (30 * (p0 - p1) + (14 * v1 + 16 * v0) * h + (3 * a0 - 2 * a1) * h2) / (2 * h2 * h2)
    c5 = (12 * (p1 - p0) - 6 * (v1 + v0) * h - (a0 - a1) * h2) / (2 * h2 * h2 * h)
    return c3, c4, c5


def evaluate_quintic(p0, v0, a0, c3, c4, c5, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity, acceleration and jerk at t of the quintic of quintic_coefficients."""
    position = p0 + t * (v0 + t * (a0 / 2 + t * (c3 + t * (c4 + t * c5))))
    velocity = v0 + t * (a0 + t * (3 * c3 + t * (4 * c4 + t * 5 * c5)))
    acceleration = a0 + t * (6 * c3 + t * (12 * c4 + t * 20 * c5))
    jerk = 6 * c3 + t * (24 * c4 + t * 60 * c5)
    return position, velocity, acceleration, jerk


def quintic_hermite(p0, v0, a0, p1, v1, a1, duration, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity, acceleration and jerk at t in [0, duration] of the quintic through the end states
    (p, v, a) at 0 and duration; every argument broadcasts (duration and t: shape (n,) or scalars, states (n, k)).
    Scalar times stay Python floats: a driver's loop calls this every period."""
    if np.ndim(duration):
        h, t = np.asarray(duration, dtype=float)[..., None], np.asarray(t, dtype=float)[..., None]
    else:
        h, t = float(duration), float(t)
    return evaluate_quintic(p0, v0, a0, *quintic_coefficients(p0, v0, a0, p1, v1, a1, h), t)


class QuinticSpline:
    """Points at times (n,) s with states (n, k) and the quintic coefficients of their n - 1 pieces, computed once:
    piece k covers [times[k], times[k+1]) and the last point holds (at rest) after the end."""

    def __init__(self, times: np.ndarray, positions: np.ndarray, velocities: np.ndarray, accelerations: np.ndarray):
        self.times, self.positions, self.velocities, self.accelerations = times, positions, velocities, accelerations
        self.durations = times[1:] - times[:-1]
        self.coefficients = quintic_coefficients(
            positions[:-1],
            velocities[:-1],
            accelerations[:-1],
            positions[1:],
            velocities[1:],
            accelerations[1:],
            self.durations[:, None],
        )

    def sample(self, at: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(position, velocity, acceleration, jerk), each (m, k), at times at (m,) s."""
        at = np.asarray(at, dtype=float)
        times = self.times
        piece = np.clip(np.searchsorted(times, at, side="right") - 1, 0, len(times) - 2)
        t = np.minimum(np.clip(at - times[piece], 0.0, None), self.durations[piece])[:, None]
        result = evaluate_quintic(
            self.positions[piece],
            self.velocities[piece],
            self.accelerations[piece],
            *(c[piece] for c in self.coefficients),
            t,
        )
        after = at >= times[-1]
        if after.any():
            position, velocity, acceleration, jerk = result
            position[after] = self.positions[-1]
            velocity[after] = acceleration[after] = jerk[after] = 0.0
        return result


def sample_points(
    times: np.ndarray, positions: np.ndarray, velocities: np.ndarray, accelerations: np.ndarray, at: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(position, velocity, acceleration, jerk), each (m, k), at times at (m,) s of points at times (n,) s with
    states (n, k) (QuinticSpline, for one sampling)."""
    return QuinticSpline(times, positions, velocities, accelerations).sample(at)
