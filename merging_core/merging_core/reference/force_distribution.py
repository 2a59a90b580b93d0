"""Distribution of the required wrench P over the 12 axis forces (Du & Zou §3.1, §3.2), with bounds, as QPs.

The planner cannot choose internal forces on a position-controlled cell (they follow from stiffness x mismatch);
these solutions are the force set-points a force-controlled cell, or an internal-force alarm, would compare against.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import qpsolvers
from scipy import sparse

from merging_core.errors import ErrorCode, PlanningError

SOLVER = "clarabel"
FEASIBILITY_TOLERANCE = 1e-6  # N, accepted violation of bounds and of W F = P by the interior-point solution


@dataclass(frozen=True)
class ForceDistribution:
    """12 axis forces (N) and the largest residual |W F - P| (N or N m)."""

    axis_forces: np.ndarray
    residual: float


def distribute_forces(
    structure: np.ndarray,
    wrench: np.ndarray,
    force_limits: np.ndarray,
    weights: np.ndarray | None = None,
    joint_names: list[str] | None = None,
) -> ForceDistribution:
    """min sum w_k F_k^2 subject to W F = P and |F_k| <= F_max,k (one (6, 12) W, (6,) P).

    Raises PlanningError(INFEASIBLE_LIMITS) when no bounded distribution exists; nothing is clipped.
    """
    weights = np.ones(12) if weights is None else np.asarray(weights, dtype=float)
    if np.any(weights <= 0.0) or not np.all(np.isfinite(weights)):
        raise PlanningError(
            ErrorCode.INFEASIBLE_LIMITS, f"force weights must be finite and > 0, got {weights.tolist()}"
        )
    limits = np.asarray(force_limits, dtype=float)
    solution = qpsolvers.solve_qp(
        P=sparse.diags(2.0 * weights, format="csc"),
        q=np.zeros(12),
        A=sparse.csc_matrix(structure),
        b=np.asarray(wrench, dtype=float),
        lb=-limits,
        ub=limits,
        solver=SOLVER,
    )
    names = joint_names or [f"axis {k}" for k in range(12)]
    if solution is None:
        unbounded = np.linalg.lstsq(structure, wrench, rcond=None)[0]
        ratio = np.abs(unbounded) / limits
        worst = int(np.argmax(ratio))
        raise PlanningError(
            ErrorCode.INFEASIBLE_LIMITS,
            f"no axis force distribution within the limits exists for wrench {np.round(wrench, 3).tolist()}; "
            f"the minimum-norm one needs {unbounded[worst]:.1f} N on {names[worst]} (limit {limits[worst]:.1f} N)",
        )
    residual = float(np.abs(structure @ solution - wrench).max())
    excess = np.abs(solution) - limits
    if residual > FEASIBILITY_TOLERANCE * max(1.0, np.abs(wrench).max()) or excess.max() > FEASIBILITY_TOLERANCE:
        worst = int(np.argmax(excess))
        raise PlanningError(
            ErrorCode.INFEASIBLE_LIMITS,
            f"force distribution solver returned an inexact result: residual {residual:.3g}, "
            f"{names[worst]} at {solution[worst]:.1f} N vs limit {limits[worst]:.1f} N",
        )
    return ForceDistribution(solution, residual)


def paper_objective(axis_forces: np.ndarray, axis_velocities: np.ndarray, c1: float, c2: float) -> float:
    """Z = C1 F^T F + C2 q_dot^T q_dot of eq. 12 (N^2 and m^2/s^2 weighted)."""
    return float(c1 * axis_forces @ axis_forces + c2 * axis_velocities @ axis_velocities)


def minimize_paper_objective(
    structure: np.ndarray, wrench: np.ndarray, twist_jacobian: np.ndarray, twist: np.ndarray, c1: float, c2: float
) -> tuple[np.ndarray, np.ndarray]:
    """Minimise eq. 12 over (F, q_dot) subject to W F = P and q_dot = J twist (the velocity form of eq. 13).

    The problem is separable: q_dot is fixed by the pose trajectory, so the optimum is always F = W^+ P, whatever
    C1 > 0 and C2 (domain notes §4.3). Returned as (F N, q_dot m/s) from the QP, so that this can be checked.
    """
    hessian = sparse.block_diag([2.0 * c1 * sparse.eye(12), 2.0 * max(c2, 0.0) * sparse.eye(12)], format="csc")
    equality = sparse.bmat([[sparse.csc_matrix(structure), None], [None, sparse.eye(12)]], format="csc")
    rhs = np.concatenate([wrench, twist_jacobian @ twist])
    solution = qpsolvers.solve_qp(P=hessian, q=np.zeros(24), A=equality, b=rhs, solver=SOLVER)
    if solution is None:
        raise PlanningError(ErrorCode.INTERNAL_ERROR, "the eq. 12 QP has no solution")
    return solution[:12], solution[12:]
