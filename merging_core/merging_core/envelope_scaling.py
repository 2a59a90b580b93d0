"""The shortest jerk-limited rest-to-rest motion of a path parameter over [0, 1] whose acceleration bounds vary
along the path (a force limit just above a static load that changes with the pose; an axis' |q'(s)| that changes
with a rotation), where the S-curve's one path-wide bound would be the worst point's.

Accelerate from rest at the largest acceleration each s allows (ramping up at the jerk limit where it is below),
ramp the acceleration down onto the peak velocity (at the jerk limit, over SHORTEST_PHASE at least), cruise, and
decelerate as the time reverse of the same construction run from s = 1 under the deceleration bounds; the peak
velocity by bisection where the two meet. The bounds are per sample of a uniform grid, linear between samples:
lowered by a curvature margin so that the line stays below the true bound between samples, and by a cone (slope
jerk / velocity per unit s) so that a falling bound can be followed at the jerk limit. The motion is built in
pieces of about PIECE s within the grid intervals, each a ramp and one constant jerk (phases of a JerkPhases), each
phase checked exactly against the line it must stay under.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .force_terms import ForceTerms
from .time_scaling import JerkPhases

# s: no phase shorter (a driver's quintic through the points at both ends of a phase amplifies the rounding of
# positions as 1 / duration^3: a 1.1 ms phase showed a jerk 5e-5 relative above the limit, 20 ms gives ~1e-8)
SHORTEST_PHASE = 0.02
PIECE = 0.05  # s, the longest a piece of the accelerating motion lasts about (where its interval takes longer)
CLOSURE = 1e-9  # the phases must end at s = 1 at rest to this (s, 1/s), else the construction is refused
BISECTION_STEPS = 60  # of the peak velocity
ROUNDING = 1e-12  # relative, in the comparisons of an acceleration with its bound (covered by the force margin)
TRACK_BISECTION_STEPS = 30  # of a phase's end acceleration where the bound's rise lags behind (2^-30 of the range)


@dataclass(frozen=True)
class AccelerationBounds:
    """A parameter's limits along the path: on a uniform grid over [0, 1], the largest s_ddot >= 0 (up) and the
    largest deceleration -s_ddot >= 0 (down), 1/s^2, each (n,), linear between samples and never above the true
    bound there; velocity (1/s) and jerk (1/s^3) path-wide. force_bound: a force limit, not an axis acceleration
    limit, is the tightest somewhere."""

    up: np.ndarray
    down: np.ndarray
    velocity: float
    jerk: float
    force_bound: bool


def acceleration_bounds(
    limits: dict[str, np.ndarray],
    first: np.ndarray,
    second: np.ndarray,
    terms: ForceTerms,
    derivative_bounds: tuple[np.ndarray, np.ndarray, np.ndarray],
    velocity: float,
) -> AccelerationBounds | None:
    """The bounds of a parameter moving at most at velocity (1/s): first and second (n, 12) its axis derivatives
    and terms its axis forces at the n grid samples, derivative_bounds the path-wide (12,) bounds of the first
    three derivatives, limits the (12,) v_max, a_max, j_max, f_max (already inside any margin). None where some
    sample allows no acceleration or no jerk."""
    a, j, f = limits["a_max"], limits["j_max"], limits["f_max"]
    speed2 = velocity**2
    with np.errstate(divide="ignore", invalid="ignore"):
        axis = np.where(first != 0.0, (a - np.abs(second) * speed2) / np.abs(first), np.inf)
        rise = f - terms.static - np.maximum(terms.velocity, 0.0) * speed2  # room for F to rise, s_dot^2 <= V^2
        fall = f + terms.static + np.minimum(terms.velocity, 0.0) * speed2  # room for F to fall
        pushing, pulling = terms.accel > 0.0, terms.accel < 0.0
        up_force = np.where(pushing, rise / terms.accel, np.where(pulling, fall / -terms.accel, np.inf))
        down_force = np.where(pushing, fall / terms.accel, np.where(pulling, rise / -terms.accel, np.inf))
    up, up_by_force = _interpolation_safe_minimum(np.hstack([axis, up_force]))
    down, down_by_force = _interpolation_safe_minimum(np.hstack([axis, down_force]))
    if min(up.min(), down.min()) <= 0.0:
        return None
    d1, d2, d3 = derivative_bounds
    moving = d1 > 0.0
    peak = max(up.max(), down.max())
    jerk = float(np.min((j - 3.0 * d2 * velocity * peak - d3 * velocity**3)[moving] / d1[moving]))
    if jerk <= 0.0:
        return None
    return AccelerationBounds(up, down, velocity, jerk, bool(up_by_force or down_by_force))


def _interpolation_safe_minimum(bounds: np.ndarray) -> tuple[np.ndarray, bool]:
    """(n,) minimum over the columns of bounds (n, m), each lowered by a margin (twice the chord error its second
    differences predict) so that linear interpolation between samples stays below it; and whether a column of the
    second half (the forces) is the minimum somewhere. Columns are capped at twice the largest minimum (a far bound
    whose |q'| nears zero has an unbounded curvature and never binds)."""
    raw = bounds.min(axis=1)
    capped = np.minimum(bounds, 2.0 * raw.max())
    curvature = np.zeros_like(capped)
    curvature[1:-1] = np.maximum(capped[:-2] - 2.0 * capped[1:-1] + capped[2:], 0.0)
    curvature[0], curvature[-1] = curvature[1], curvature[-2]
    interval = np.maximum(curvature[:-1], curvature[1:]) / 4.0
    margin = np.maximum(np.vstack([interval[:1], interval]), np.vstack([interval, interval[-1:]]))
    lowered = capped - margin
    tightest = np.argmin(lowered, axis=1)
    return lowered.min(axis=1), bool(np.any(tightest >= bounds.shape[1] // 2))


@dataclass(frozen=True)
class _Pieces:
    """The accelerating motion from rest, phases of constant jerk: each one's start (s, s_dot, s_ddot), duration s,
    jerk, and phi at its end (the velocity it reaches if its acceleration ramps down from there, _ramp_down); cone
    the bound it stays under ((n,) on the uniform grid, linear between samples)."""

    start: np.ndarray  # (k, 3)
    duration: np.ndarray
    jerk: np.ndarray
    phi: np.ndarray
    jerk_limit: float
    cone: np.ndarray


def _accelerating(bound: np.ndarray, velocity: float, jerk_limit: float) -> _Pieces:
    """Phases under bound ((n,) on the uniform grid, in the direction of travel) until phi reaches velocity: each
    grid interval in pieces of about PIECE s (the whole interval where it takes less), in each a ramp while the
    acceleration is below the piece's lowest bound (at the jerk limit, or over SHORTEST_PHASE), then one constant
    jerk onto the bound at the piece's end."""
    n = len(bound)
    h = 1.0 / (n - 1)
    step = jerk_limit * h / velocity * np.arange(n)
    cone = np.minimum.accumulate((bound + step)[::-1])[::-1] - step
    starts, durations, jerks, phis = [], [], [], []
    state = [0.0, 0.0, 0.0]

    def add(tau: float, jerk: float) -> None:
        s, v, a = state
        starts.append(tuple(state))
        durations.append(tau)
        jerks.append(jerk)
        state[:] = (
            s + v * tau + a * tau**2 / 2.0 + jerk * tau**3 / 6.0,
            v + a * tau + jerk * tau**2 / 2.0,
            a + jerk * tau,
        )
        phis.append(state[1] + state[2] * _ramp_down(state[2], jerk_limit) / 2.0)

    k = 0
    while k < n - 1 and (not phis or phis[-1] < velocity):
        s, v, a = state
        slope = (cone[k + 1] - cone[k]) / h
        line = cone[k] + slope * (s - k * h)
        reach = v * PIECE + max(a, line) * PIECE**2 / 2.0  # about what PIECE s cover
        end = s + reach if (k + 1) * h - s > 2.5 * reach else (k + 1) * h  # no remainder much shorter than PIECE
        target = line + slope * (end - s)
        tau = _ramp_time(end - s, v, a, jerk_limit)
        if a + jerk_limit * tau <= target * (1.0 + ROUNDING) and _under_line(v, a, line, slope, jerk_limit, tau):
            add(tau, jerk_limit)
        else:
            level = min(line, target)
            ramp = max((level - a) / jerk_limit, SHORTEST_PHASE)
            jerk = (level - a) / ramp
            covered = v * ramp + a * ramp**2 / 2.0 + jerk * ramp**3 / 6.0
            after = v + a * ramp + jerk * ramp**2 / 2.0
            if (
                level > a
                and covered < end - s
                and _track_time(end - s - covered, after, level, level) >= SHORTEST_PHASE
            ):
                add(ramp, jerk)
            s_now = state[0]
            _track(state, end, line + slope * (s_now - s), slope, jerk_limit, add)
        if end == (k + 1) * h:
            k += 1
    return _Pieces(np.array(starts), np.array(durations), np.array(jerks), np.array(phis), jerk_limit, cone)


def _ramp_down(a: float, jerk_limit: float) -> float:
    """s: how long the acceleration a takes to ramp down to zero, at the jerk limit but over SHORTEST_PHASE at
    least (it gains a * that / 2 of velocity)."""
    return max(a / jerk_limit, SHORTEST_PHASE)


def _under_line(v: float, a: float, line: float, slope: float, jerk: float, tau: float) -> bool:
    """Whether s_ddot = a + jerk t stays <= line + slope (s(t) - s(0)) over t in [0, tau] from s_dot = v >= 0,
    s_ddot >= 0, given that it does at tau (to ROUNDING). Exact: where the line falls, s(t) lags behind its chord
    and the line stays above the chord of its two ends; where it rises, the difference is concave in t, largest at
    t = 0 or where s_dot = jerk / slope."""
    if a > line + ROUNDING * abs(line):
        return False
    if slope <= 0.0 or jerk <= slope * v:  # the line falls, or rises at least as fast as s_ddot from the start on
        return True
    c = jerk / slope - v  # v + a t + jerk t^2 / 2 = jerk / slope
    t = min(2.0 * c / (a + math.sqrt(a * a + 2.0 * jerk * c)), tau)
    line_there = line + slope * (v * t + a * t * t / 2.0 + jerk * t**3 / 6.0)
    return a + jerk * t <= line_there + ROUNDING * abs(line_there)


def _track(state, end: float, line: float, slope: float, jerk_limit: float, add) -> None:
    """One constant jerk from state to s = end, its acceleration under line + slope (s - state's s): the largest
    end acceleration at most the line's there (bisection where the line's rise lags behind), jerk >= -jerk_limit."""
    s, v, a = state
    distance = end - s
    target = line + slope * distance
    tau = _track_time(distance, v, a, target)
    if not _under_line(v, a, line, slope, (target - a) / tau, tau):
        low, high = a, target
        for _ in range(TRACK_BISECTION_STEPS):
            middle = 0.5 * (low + high)
            tau = _track_time(distance, v, a, middle)
            low, high = (middle, high) if _under_line(v, a, line, slope, (middle - a) / tau, tau) else (low, middle)
        target = low
        tau = _track_time(distance, v, a, target)
    jerk = (target - a) / tau
    if jerk < -jerk_limit:  # the cone's slope assumes s_dot <= velocity; never steeper than the limit
        tau, jerk = _falling_time(distance, v, a, jerk_limit), -jerk_limit
    add(tau, jerk)


def _ramp_time(h: float, v: float, a: float, jerk: float) -> float:
    """tau > 0 with v tau + a tau^2 / 2 + jerk tau^3 / 6 = h (v, a >= 0, jerk > 0): Newton from above."""
    tau = min(
        h / v if v > 0.0 else math.inf, math.sqrt(2.0 * h / a) if a > 0.0 else math.inf, (6.0 * h / jerk) ** (1 / 3)
    )
    for _ in range(50):
        excess = v * tau + a * tau * tau / 2.0 + jerk * tau**3 / 6.0 - h
        update = excess / (v + a * tau + jerk * tau * tau / 2.0)
        tau -= update
        if update <= 1e-15 * tau:
            break
    return tau


def _track_time(h: float, v: float, a: float, a_end: float) -> float:
    """tau > 0 with v tau + (2 a + a_end) tau^2 / 6 = h (acceleration linear from a to a_end)."""
    c = (2.0 * a + a_end) / 6.0
    return 2.0 * h / (v + math.sqrt(max(v * v + 4.0 * c * h, 0.0)))


def _falling_time(h: float, v: float, a: float, jerk: float) -> float:
    """The smallest tau > 0 with v tau + a tau^2 / 2 - jerk tau^3 / 6 = h."""
    roots = np.roots([-jerk / 6.0, a / 2.0, v, -h])
    real = roots[(np.abs(roots.imag) < 1e-12) & (roots.real > 0.0)].real
    return float(real.min()) if len(real) else math.inf


@dataclass(frozen=True)
class _Approach:
    """How an accelerating motion reaches a peak velocity: the pieces kept, the part of the next one, then the
    ramp of the acceleration down to zero; and the distance (in s) all of it covers."""

    durations: list
    jerks: list
    distance: float


def _approach(pieces: _Pieces, peak: float) -> _Approach | None:
    """The motion onto peak (1/s), or None if the pieces do not reach it, it would need a phase < SHORTEST_PHASE,
    or its ramp down would cross a bound."""
    reached = pieces.phi >= peak
    if not reached.any():
        return None
    k = int(np.argmax(reached))
    (s0, v0, a0), jerk, limit = pieces.start[k], pieces.jerk[k], pieces.jerk_limit
    tau = _cut(v0, a0, jerk, pieces.duration[k], limit, peak)
    durations, jerks = list(pieces.duration[:k]), list(pieces.jerk[:k])
    if tau >= SHORTEST_PHASE:
        s = s0 + v0 * tau + a0 * tau**2 / 2.0 + jerk * tau**3 / 6.0
        v, a = v0 + a0 * tau + jerk * tau**2 / 2.0, a0 + jerk * tau
        durations.append(tau)
        jerks.append(jerk)
        ramp = _ramp_down(a, limit)
    else:  # too short a part: ramp down from the phase's start, more slowly, onto peak
        s, v, a = s0, v0, a0
        if peak <= v0 or a0 <= 0.0:
            return None
        ramp = 2.0 * (peak - v0) / a0
    if min(durations, default=SHORTEST_PHASE) < SHORTEST_PHASE:
        return None
    distance = v * ramp + a * ramp**2 / 3.0
    if ramp > a / limit and not _stays_under(pieces.cone, s, v, a, ramp):  # slower than the cone assumes
        return None
    durations.append(ramp)
    jerks.append(-a / ramp)
    return _Approach(durations, jerks, s + distance)


def _cut(v0: float, a0: float, jerk: float, duration: float, limit: float, peak: float) -> float:
    """The first tau in [0, duration] of a phase from (v0, a0) at jerk where phi = s_dot + s_ddot _ramp_down / 2
    reaches peak (it is below at 0): in each of phi's two forms (ramp at the jerk limit, or over SHORTEST_PHASE) a
    quadratic in tau."""
    at_limit = (jerk / 2.0 + jerk * jerk / (2.0 * limit), a0 + a0 * jerk / limit, v0 + a0 * a0 / (2.0 * limit) - peak)
    at_shortest = (jerk / 2.0, a0 + jerk * SHORTEST_PHASE / 2.0, v0 + a0 * SHORTEST_PHASE / 2.0 - peak)
    found = duration
    for coefficients, slow in ((at_limit, True), (at_shortest, False)):
        for tau in np.roots(coefficients):
            if abs(tau.imag) < 1e-12 and 0.0 <= tau.real < found:
                a = a0 + jerk * tau.real
                if (a / limit >= SHORTEST_PHASE) == slow:
                    found = float(tau.real)
    return found


def _stays_under(cone: np.ndarray, start: float, v: float, a: float, ramp: float) -> bool:
    """Whether s_ddot ramping down linearly from a to 0 over ramp s, from s = start at s_dot = v, stays under cone:
    where the cone falls along s it stays above the chord of its samples in t (s(t) is convex), where it rises the
    falling s_ddot only gains on it; so the samples it crosses and the end decide."""
    n = len(cone)
    h = 1.0 / (n - 1)
    end = start + v * ramp + a * ramp**2 / 3.0
    if end > 1.0:
        return False
    jerk = -a / ramp
    crossed = np.arange(math.floor(start / h) + 1, math.ceil(end / h))
    for sample, target in ((int(k), k * h) for k in crossed):
        t = (target - start) / v if v > 0.0 else ramp
        for _ in range(20):
            t -= (v * t + a * t * t / 2.0 + jerk * t**3 / 6.0 - (target - start)) / (v + a * t + jerk * t * t / 2.0)
        if a + jerk * t > cone[sample] * (1.0 + ROUNDING):
            return False
    return bool(a + jerk * ramp <= np.interp(end, np.linspace(0.0, 1.0, n), cone) * (1.0 + ROUNDING))


def envelope_phases(bounds: AccelerationBounds) -> JerkPhases | None:
    """The shortest motion from rest at 0 to rest at 1 under bounds, or None where the construction needs a phase
    shorter than SHORTEST_PHASE (short moves: the S-curve serves them) or does not close."""
    velocity, jerk = bounds.velocity, bounds.jerk
    accelerating = _accelerating(bounds.up, velocity, jerk)
    decelerating = _accelerating(bounds.down[::-1], velocity, jerk)

    def meeting(peak: float):
        ahead, behind = _approach(accelerating, peak), _approach(decelerating, peak)
        if ahead is None or behind is None:
            return None
        cruise = (1.0 - ahead.distance - behind.distance) / peak
        return (ahead, behind, cruise) if cruise >= SHORTEST_PHASE else None

    found = meeting(velocity)
    if found is None:
        low, high = 0.0, velocity
        for _ in range(BISECTION_STEPS):
            middle = 0.5 * (low + high)
            candidate = meeting(middle)
            low, high = (middle, high) if candidate is not None else (low, middle)
            found = candidate or found
        if found is None:
            return None
    ahead, behind, cruise = found
    durations = [*ahead.durations, cruise, *behind.durations[::-1]]
    jerks = [*ahead.jerks, 0.0, *behind.jerks[::-1]]
    phases = JerkPhases((0.0, 0.0, 0.0), np.array(durations), np.array(jerks))
    end = phases.states[-1]
    if abs(end[0] - 1.0) > CLOSURE or abs(end[1]) > CLOSURE:
        return None
    return phases
