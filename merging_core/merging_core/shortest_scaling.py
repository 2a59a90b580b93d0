"""The shortest time scalings of one path under the v, a, jerk and force limits of all 12 axes: the jerk-limited
S-curve (time_optimal) and the paper's quintic (closed form, and its §3.3 bisection for comparison)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .envelope_scaling import acceleration_bounds, envelope_phases
from .errors import ErrorCode, PlanningError
from .force_terms import ForceTerms, bound_between_neighbours, check_static_forces, force_terms
from .geodesic_path import GeodesicPath
from .path_warp import LEAST_GAIN, velocity_warp, warped_axis_derivatives, warped_derivative_bounds, warped_force_terms
from .system_model import SystemModel
from .time_scaling import JerkProfileScaling, QuinticScaling, SCurveScaling, WarpedScaling

QUINTIC_GRID = 4001  # tau samples for the closed-form quintic duration
QUINTIC_MARGIN = 1e-6  # relative, covers the peaks between grid samples
# relative: the S-curve keeps this far inside v, a and jerk limits, which covers the drivers' interpolation of the
# trajectory points (its jerk departs from the plan's by ~1e-9 relative on a rotating path)
S_CURVE_MARGIN = 1e-6
# relative, for the S-curve on a warped parameter: the drivers' quintic interpolation follows the warp's spline
# less closely (a jerk 1.2e-6 relative above the plan's was seen on a random cell; 1e-4 costs 1e-4 of the time)
WARPED_MARGIN = 1e-4
# relative, inside the force limits for the envelope motion, which touches its force bounds: the rounding of that
# equality (a relative margin of 1e-6 on a 30 kN limit took 10-20 % of a 0.2 N headroom)
ENVELOPE_FORCE_MARGIN = 1e-9
# path samples for the S-curve's force bounds (bounded between them: bound_between_neighbours) and the envelope's
# acceleration bounds (linear between them, below a curvature margin)
FORCE_GRID = 129
HALVINGS = 200  # of the velocity bound, while it leaves no acceleration


class ShortestSCurve(NamedTuple):
    scaling: SCurveScaling | JerkProfileScaling | WarpedScaling
    force_bound: bool  # a force limit, not an axis acceleration limit, bounds s_ddot (somewhere)


def time_optimal_scaling(model: SystemModel, path: GeodesicPath, velocity_cap: float = math.inf) -> ShortestSCurve:
    """The shortest of: the S-curve of s with the largest constant (s_dot, s_ddot, s_dddot) bounds that keep every
    axis within its v, a, jerk and force limits at every s (conservative in the curvature terms, which are ~1e-3 of
    the total; the force bound interval by interval: the static, acceleration and velocity terms of one interval
    together); the envelope motion of s (envelope_scaling: the acceleration each s allows, where a force limit or
    an axis' |q'| makes it vary along the path); where the path's velocity limit varies (a rotation), both on the
    warped parameter of path_warp. velocity_cap bounds s_dot (the docking creep, a translation: the S-curve)."""
    grid = np.linspace(0.0, 1.0, FORCE_GRID)
    terms = force_terms(model, path, grid)
    check_static_forces(model, terms.static, model.axis_limit("f_max"))
    derivative_bounds = path.derivative_bounds()
    plain = _bounded_s_curve(model, derivative_bounds, terms, velocity_cap, S_CURVE_MARGIN)
    if velocity_cap < math.inf:
        return plain
    d = path.axis_derivatives(grid)
    candidates = [plain, _envelope(model, (d.first, d.second), terms, derivative_bounds, plain, S_CURVE_MARGIN)]
    warp = velocity_warp(model, path)
    if warp is not None:
        bounds, warped_terms = warped_derivative_bounds(path, warp), warped_force_terms(model, path, warp, grid)
        try:
            warped = _bounded_s_curve(model, bounds, warped_terms, math.inf, WARPED_MARGIN)
        except PlanningError:  # its force samples, at other s, bound a static load up to a limit: the plain ones stand
            warped = None
        if warped is not None:
            candidates.append(ShortestSCurve(WarpedScaling(warped.scaling, warp), warped.force_bound))
            first, second, _ = warped_axis_derivatives(path, warp, grid)
            envelope = _envelope(model, (first, second), warped_terms, bounds, warped, WARPED_MARGIN)
            if envelope is not None:
                candidates.append(ShortestSCurve(WarpedScaling(envelope.scaling, warp), envelope.force_bound))
    return min((c for c in candidates if c is not None), key=lambda c: c.scaling.duration)


def _envelope(
    model: SystemModel, derivatives, terms: ForceTerms, derivative_bounds, s_curve: ShortestSCurve, margin: float
) -> ShortestSCurve | None:
    """The envelope motion of a parameter with axis derivatives (first, second) and force terms at the FORCE_GRID
    samples, margin (relative) inside the v, a and jerk limits and ENVELOPE_FORCE_MARGIN inside the force limits, at the
    velocity bound of its axes (halved while a cruise there would leave some sample no acceleration); None where
    it cannot be built (envelope_phases) or can gain nothing on the S-curve: neither a bound nor the velocity more
    than LEAST_GAIN above the S-curve's."""
    limits = {name: model.axis_limit(name) * (1.0 - margin) for name in ("v_max", "a_max", "j_max")}
    limits["f_max"] = model.axis_limit("f_max") * (1.0 - ENVELOPE_FORCE_MARGIN)
    moving = derivative_bounds[0] > 0.0
    velocity = float(np.min(limits["v_max"][moving] / derivative_bounds[0][moving]))
    for _ in range(HALVINGS):
        bounds = acceleration_bounds(limits, *derivatives, terms, derivative_bounds, velocity)
        if bounds is not None:
            break
        velocity *= 0.5
    else:
        return None
    scale = 1.0 + LEAST_GAIN
    peak = max(bounds.up.max(), bounds.down.max())
    if peak <= s_curve.scaling.a_max * scale and bounds.velocity <= s_curve.scaling.v_max * scale:
        return None
    phases = envelope_phases(bounds)
    if phases is None:
        return None
    return ShortestSCurve(JerkProfileScaling(phases), bounds.force_bound)


def _bounded_s_curve(
    model: SystemModel, derivative_bounds, terms: ForceTerms, velocity_cap: float, margin: float
) -> ShortestSCurve:
    """The S-curve of a parameter whose axis derivatives are bounded by derivative_bounds ((12,) bounds of the
    first, second and third) and whose axis forces are terms (at FORCE_GRID samples, bounded between them), margin
    (relative) inside the v, a and jerk limits."""
    v, a, j = (model.axis_limit(name) * (1.0 - margin) for name in ("v_max", "a_max", "j_max"))
    f = model.axis_limit("f_max")
    d1, d2, d3 = derivative_bounds
    (static_low, static_high), (accel_low, accel_high), (velocity_low, velocity_high) = (
        bound_between_neighbours(x) for x in (terms.static, terms.accel, terms.velocity)
    )
    accel = np.maximum(np.abs(accel_low), np.abs(accel_high))
    reached = np.maximum(static_high / f, -static_low / f)
    if np.any(reached >= 1.0):
        interval, axis = np.unravel_index(np.argmax(reached), reached.shape)
        load = (
            static_high[interval, axis] if static_high[interval, axis] / f[axis] >= 1.0 else static_low[interval, axis]
        )
        raise PlanningError(
            ErrorCode.INFEASIBLE_LIMITS,
            f"{model.joint_names[axis]}: static load up to {abs(load):.1f} N along the path (bound between "
            f"{FORCE_GRID} samples) reaches its force limit {f[axis]:.1f} N; no motion can respect it",
        )
    pushing = accel > 0.0
    divisor = np.where(pushing, accel, 1.0)
    moving = d1 > 0.0
    sd = min(velocity_cap, float(np.min(v[moving] / d1[moving])))
    with np.errstate(divide="ignore"):
        sd = min(sd, float(np.min(np.sqrt(0.5 * a / d2))))
    for _ in range(HALVINGS):
        sdd_axes = (a - d2 * sd**2)[moving] / d1[moving]
        # at each interval of the path, both signs of s_ddot with the velocity term at its worst for s_dot <= sd
        room_up = f - static_high - np.maximum(velocity_high, 0.0) * sd**2
        room_down = f + static_low + np.minimum(velocity_low, 0.0) * sd**2
        sdd_force = np.where(pushing, np.minimum(room_up, room_down) / divisor, np.inf)
        sdd = float(min(sdd_axes.min(), sdd_force.min()))
        sddd = float(np.min((j - 3.0 * d2 * sd * sdd - d3 * sd**3)[moving] / d1[moving])) if sdd > 0.0 else -1.0
        if sdd > 0.0 and sddd > 0.0:
            return ShortestSCurve(SCurveScaling(sd, sdd, sddd), bool(sdd_force.min() < sdd_axes.min()))
        sd *= 0.5
    raise PlanningError(
        ErrorCode.INFEASIBLE_LIMITS, "no time scaling satisfies the acceleration, jerk and force limits"
    )


@dataclass(frozen=True)
class QuinticBounds:
    """Per-sample numerators of the quintic's limits as functions of the duration T."""

    velocity: np.ndarray  # |q_dot| = velocity / T
    acceleration: np.ndarray  # |q_ddot| = acceleration / T^2
    jerk: np.ndarray  # |q_dddot| = jerk / T^3
    force_static: np.ndarray  # F = force_static + force_dynamic / T^2
    force_dynamic: np.ndarray


def quintic_bounds(model: SystemModel, path: GeodesicPath, samples: int = QUINTIC_GRID) -> QuinticBounds:
    tau = np.linspace(0.0, 1.0, samples)
    u, u1, u2, u3 = QuinticScaling.unit(tau)
    d = path.axis_derivatives(u)
    terms = force_terms(model, path, u)
    return QuinticBounds(
        velocity=np.abs(d.first * u1[:, None]),
        acceleration=np.abs(d.first * u2[:, None] + d.second * (u1**2)[:, None]),
        jerk=np.abs(d.first * u3[:, None] + 3.0 * d.second * (u1 * u2)[:, None] + d.third * (u1**3)[:, None]),
        force_static=terms.static,
        force_dynamic=terms.accel * u2[:, None] + terms.velocity * (u1**2)[:, None],
    )


def closed_form_quintic_duration(model: SystemModel, bounds: QuinticBounds) -> float:
    """Shortest T with every sampled limit met: the maximum of the per-sample closed-form bounds (no search)."""
    v, a, j, f = (model.axis_limit(name) for name in ("v_max", "a_max", "j_max", "f_max"))
    check_static_forces(model, bounds.force_static, f)
    dynamic, static = bounds.force_dynamic, bounds.force_static
    headroom = np.where(dynamic > 0.0, f - static, f + static)
    force_t2 = np.abs(dynamic) / headroom
    return float(
        max(
            (bounds.velocity / v).max(),
            np.sqrt((bounds.acceleration / a).max()),
            np.cbrt((bounds.jerk / j).max()),
            np.sqrt(force_t2.max()),
        )
    )


def quintic_feasible(model: SystemModel, bounds: QuinticBounds, duration: float) -> bool:
    v, a, j, f = (model.axis_limit(name) for name in ("v_max", "a_max", "j_max", "f_max"))
    forces = bounds.force_static + bounds.force_dynamic / duration**2
    return bool(
        np.all(bounds.velocity / duration <= v)
        and np.all(bounds.acceleration / duration**2 <= a)
        and np.all(bounds.jerk / duration**3 <= j)
        and np.all(np.abs(forces) <= f)
    )


def bisect_quintic_duration(model: SystemModel, bounds: QuinticBounds, relative_tolerance: float = 1e-9) -> float:
    """The paper's §3.3 search: bisection on t_end until the feasibility boundary is bracketed to the tolerance."""
    low, high = 1e-3, 1.0
    while not quintic_feasible(model, bounds, high):
        low, high = high, 2.0 * high
        if high > 1e7:
            raise PlanningError(ErrorCode.INFEASIBLE_LIMITS, "no quintic duration below 1e7 s meets the limits")
    while high - low > relative_tolerance * high:
        middle = 0.5 * (low + high)
        if quintic_feasible(model, bounds, middle):
            high = middle
        else:
            low = middle
    return high
