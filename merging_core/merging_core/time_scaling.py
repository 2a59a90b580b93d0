"""Rest-to-rest scalar time scalings s(t) from 0 to 1: the paper's quintic, a time-optimal jerk-limited S-curve, and
an S-curve of a warped parameter (s = warp(sigma), the S-curve on sigma).

evaluate(t) returns (s, s_dot, s_ddot, s_dddot) for t in [0, duration]; outside, the end state at rest.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

# s: a constant-acceleration phase shorter than this is removed by lowering the jerk (by < MIN_PHASE a / v
# relative), so that no phase is too short for the drivers' interpolation between trajectory points
MIN_PHASE = 1e-3


@dataclass(frozen=True)
class QuinticScaling:
    """u(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = t / duration (Du & Zou eq. 19)."""

    duration: float

    # Peaks per unit tau of |u'|, |u''|, |u'''|.
    PEAK_FIRST = 1.875
    PEAK_SECOND = 10.0 / math.sqrt(3.0)
    PEAK_THIRD = 60.0

    @staticmethod
    def unit(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """u and its first three derivatives with respect to tau."""
        tau = np.clip(tau, 0.0, 1.0)
        u = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        u1 = 30.0 * tau**2 * (1.0 - tau) ** 2
        u2 = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau)
        u3 = 60.0 * (1.0 - 6.0 * tau + 6.0 * tau**2)
        return u, u1, u2, u3

    @property
    def switch_times(self) -> np.ndarray:
        """Interior instants (s) where the jerk jumps: none, the quintic is smooth."""
        return np.zeros(0)

    def evaluate(self, t: np.ndarray):
        t = np.asarray(t, dtype=float)
        u, u1, u2, u3 = self.unit(t / self.duration)
        inside = (t >= 0.0) & (t <= self.duration)
        duration = self.duration
        return u, u1 / duration * inside, u2 / duration**2 * inside, u3 / duration**3 * inside


@dataclass(frozen=True)
class JerkPhases:
    """A motion of piecewise constant jerk from an initial (position, velocity, acceleration), any units x:
    durations (k,) s and jerks (k,) x/s^3; after the last phase it holds its final state at zero acceleration."""

    initial: tuple[float, float, float]
    durations: np.ndarray
    jerks: np.ndarray

    def __post_init__(self):
        states = np.zeros((len(self.durations) + 1, 3))  # position, velocity, acceleration at each phase start
        states[0] = self.initial
        for k, (tau, jerk) in enumerate(zip(self.durations, self.jerks, strict=True)):
            x, v, a = states[k]
            states[k + 1] = (
                x + v * tau + a * tau**2 / 2.0 + jerk * tau**3 / 6.0,
                v + a * tau + jerk * tau**2 / 2.0,
                a + jerk * tau,
            )
        object.__setattr__(self, "starts", np.concatenate([[0.0], np.cumsum(self.durations)]))
        object.__setattr__(self, "states", states)

    @property
    def duration(self) -> float:
        return float(self.starts[-1])

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(position, velocity, acceleration, jerk) at t (s from the start, clipped to [0, duration])."""
        local = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        phase = np.clip(np.searchsorted(self.starts, local, side="right") - 1, 0, len(self.durations) - 1)
        tau = local - self.starts[phase]
        x0, v0, a0 = self.states[phase].T
        jerk = np.where(np.asarray(t) < self.duration, self.jerks[phase], 0.0)
        x = x0 + v0 * tau + a0 * tau**2 / 2.0 + self.jerks[phase] * tau**3 / 6.0
        v = v0 + a0 * tau + self.jerks[phase] * tau**2 / 2.0
        a = a0 + self.jerks[phase] * tau
        return x, v, a, jerk


class _PhaseProfile:
    """s(t) along phases (a JerkPhases from rest at s = 0 to rest at s = 1), slowed down uniformly by time_scale
    >= 1 (t -> t / time_scale)."""

    @property
    def unscaled_duration(self) -> float:
        return self.phases.duration

    @property
    def duration(self) -> float:
        return self.unscaled_duration * self.time_scale

    @property
    def switch_times(self) -> np.ndarray:
        """Interior instants (s) where the jerk jumps: the starts of the non-empty phases after the first."""
        starts = self.phases.starts[1:-1][self.phases.durations[1:] > 0.0] * self.time_scale
        return starts[(starts > 0.0) & (starts < self.duration)]

    def time_scaled(self, duration: float):
        """The same profile slowed down uniformly to last duration s (>= this one's unscaled duration)."""
        return dataclasses.replace(self, time_scale=duration / self.unscaled_duration)

    def evaluate(self, t: np.ndarray):
        t = np.asarray(t, dtype=float)
        k = self.time_scale
        s, sd, sdd, jerk = self.phases.evaluate(t / k)
        inside = (t >= 0.0) & (t < self.duration)
        s = np.where(t >= self.duration, 1.0, s)
        return s, sd / k * inside, sdd / k**2 * inside, jerk / k**3 * inside


@dataclass(frozen=True)
class SCurveScaling(_PhaseProfile):
    """Time-optimal rest-to-rest motion of s over [0, 1] with |s_dot| <= v, |s_ddot| <= a, |s_dddot| <= j.

    Seven phases of constant jerk (+j, 0, -j, 0, -j, 0, +j); the closed form of the minimum time.
    """

    v_max: float
    a_max: float
    j_max: float
    time_scale: float = 1.0

    def __post_init__(self):
        v, a, j = self.v_max, self.a_max, self.j_max
        if v * j < a * a:  # the acceleration limit is not reached on the way to v
            a = math.sqrt(v * j)
        elif v / a - a / j < MIN_PHASE:  # too short a constant-acceleration phase: a slightly lower jerk removes it
            j = min(a * a / v, j)  # never above the limit, also by rounding
        accel_time = v / a + a / j
        if v * accel_time < 1.0:
            peak_velocity, peak_acceleration = v, a
        else:
            # The velocity limit is not reached: the peak velocity solves v T_acc(v) = 1.
            a, j = self.a_max, self.j_max
            peak_velocity = 0.5 * a * (-a / j + math.sqrt((a / j) ** 2 + 4.0 / a))
            peak_acceleration = a
            if peak_velocity * j < a * a:
                peak_velocity = (j / 4.0) ** (1.0 / 3.0)
                peak_acceleration = math.sqrt(peak_velocity * j)
            elif peak_velocity / a - a / j < MIN_PHASE:  # as above: the pure-jerk profile that just reaches a
                j = min(math.sqrt(2.0 * a**3), j)
                peak_velocity = a * a / j
        jerk_time = peak_acceleration / j
        constant_acceleration_time = peak_velocity / peak_acceleration - jerk_time
        accel_time = 2.0 * jerk_time + constant_acceleration_time
        cruise_time = max(0.0, (1.0 - peak_velocity * accel_time) / peak_velocity)
        durations = np.array(
            [
                jerk_time,
                constant_acceleration_time,
                jerk_time,
                cruise_time,
                jerk_time,
                constant_acceleration_time,
                jerk_time,
            ]
        )
        phases = JerkPhases((0.0, 0.0, 0.0), durations, np.array([j, 0.0, -j, 0.0, -j, 0.0, j]))
        object.__setattr__(self, "phases", phases)
        object.__setattr__(self, "peak_velocity", peak_velocity)
        object.__setattr__(self, "peak_acceleration", peak_acceleration)


@dataclass(frozen=True)
class JerkProfileScaling(_PhaseProfile):
    """Rest-to-rest motion of s over [0, 1] along any phases of constant jerk (envelope_scaling's)."""

    phases: JerkPhases
    time_scale: float = 1.0


@dataclass(frozen=True)
class WarpedScaling:
    """s(t) = warp(sigma(t)): the S-curve moves sigma over [0, 1], warp (a BSpline, increasing, warp(0) = 0,
    warp(1) = 1, continuous up to its 4th derivative) maps it to s. Derivatives by the chain rule; the jerk jumps
    only where the S-curve's does."""

    inner: SCurveScaling
    warp: object

    @property
    def duration(self) -> float:
        return self.inner.duration

    @property
    def switch_times(self) -> np.ndarray:
        return self.inner.switch_times

    def time_scaled(self, duration: float) -> WarpedScaling:
        return WarpedScaling(self.inner.time_scaled(duration), self.warp)

    def evaluate(self, t: np.ndarray):
        sigma, sd, sdd, sddd = self.inner.evaluate(t)
        sigma = np.clip(sigma, 0.0, 1.0)
        w1, w2, w3 = (self.warp(sigma, k) for k in (1, 2, 3))
        s = np.where(sigma >= 1.0, 1.0, self.warp(sigma))
        return (
            s,
            w1 * sd,
            w2 * sd**2 + w1 * sdd,
            w3 * sd**3 + 3.0 * w2 * sd * sdd + w1 * sddd,
        )
