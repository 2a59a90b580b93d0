"""A warp s = S(sigma) of a path's parameter that levels its velocity limit: an S-curve on sigma then cruises each
part of the path as fast as its own limiting axis allows, instead of everywhere at the speed of the path's worst
point (a 10 deg rotation: 3.1 % slower than TOPP-RA(v, a, F) + a/j before, 0.11 % with the warp).

sigma(s) is proportional to the integral of g(s) = || (q_k'(s) / v_k)_k ||_p, a smooth stand-in for the largest
axis' |q'| / v_max (p = WARP_NORM; the largest alone has kinks where the limiting axis changes, which a jerk limit
cannot follow); S is its inverse as a quintic interpolating spline (continuous up to the 4th derivative). The
S-curve's bounds then come from the sigma-derivatives of the axes and the forces expressed in sigma (chain rule).
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import BSpline, make_interp_spline

from .force_terms import ForceTerms, bound_between_neighbours, force_terms
from .geodesic_path import GeodesicPath
from .system_model import SystemModel

WARP_NORM = 64  # p of g's p-norm over the 12 axes: 12^(1/p) = 1.04 at most above the largest ratio, and smooth
WARP_GRID = 513  # s samples of g, integrated by the trapezoidal rule
BOUND_GRID = 2049  # sigma samples of the axes' sigma-derivatives (bounded between them: bound_between_neighbours)
# a warp is built only where it can shorten a cruise by more than this, relative: where the largest |q'| / v_max
# averages that far below its peak (the default 20 mm / 0.3 deg move: 0.11 %, a 10 deg rotation: 3 %)
LEAST_GAIN = 5e-3


def velocity_warp(model: SystemModel, path: GeodesicPath) -> BSpline | None:
    """S(sigma), or None where the velocity limit is flat to LEAST_GAIN (every translation: q' is constant)."""
    s = np.linspace(0.0, 1.0, WARP_GRID)
    ratios = np.abs(path.axis_derivatives(s).first) / model.axis_limit("v_max")
    largest = ratios.max(axis=1)
    if largest.min() <= 0.0 or 1.0 - largest.mean() / largest.max() < LEAST_GAIN:
        return None
    g = largest * np.sum((ratios / largest[:, None]) ** WARP_NORM, axis=1) ** (1.0 / WARP_NORM)
    sigma = np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * np.diff(s))])
    warp = make_interp_spline(sigma / sigma[-1], s, k=5)
    if warp(np.linspace(0.0, 1.0, BOUND_GRID), 1).min() <= 0.0:
        return None  # not increasing (it never was here): no warp rather than a path run backwards
    return warp


def warped_axis_derivatives(
    path: GeodesicPath, warp: BSpline, sigma: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(n, 12) dq/dsigma, d2q/dsigma2, d3q/dsigma3 at sigma (chain rule through s = warp(sigma))."""
    w1, w2, w3 = (warp(sigma, k)[:, None] for k in (1, 2, 3))
    d = path.axis_derivatives(warp(sigma))
    return (
        d.first * w1,
        d.second * w1**2 + d.first * w2,
        d.third * w1**3 + 3.0 * d.second * w1 * w2 + d.first * w3,
    )


def warped_derivative_bounds(path: GeodesicPath, warp: BSpline) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(12,) bounds of |dq/dsigma|, |d2q/dsigma2|, |d3q/dsigma3| over sigma in [0, 1] (between BOUND_GRID samples)."""
    bounds = []
    for values in warped_axis_derivatives(path, warp, np.linspace(0.0, 1.0, BOUND_GRID)):
        low, high = bound_between_neighbours(values)
        bounds.append(np.maximum(np.abs(high), np.abs(low)).max(axis=0))
    return tuple(bounds)


def warped_force_terms(model: SystemModel, path: GeodesicPath, warp: BSpline, sigma: np.ndarray) -> ForceTerms:
    """F = static + accel sigma_ddot + velocity sigma_dot^2 at sigma: s_ddot = S'' sigma_dot^2 + S' sigma_ddot and
    s_dot^2 = S'^2 sigma_dot^2 regroup the path's own terms."""
    terms = force_terms(model, path, warp(sigma))
    w1, w2 = (warp(sigma, k)[:, None] for k in (1, 2))
    return ForceTerms(terms.static, terms.accel * w1, terms.accel * w2 + terms.velocity * w1**2)
