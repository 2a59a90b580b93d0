"""Planner benchmark on the default scenario: planning wall time, motion duration, ratio to the paper's quintic,
and TOPP-RA (PyPI toppra, benchmark only) on the same SE(3) path with the same v and a limits, in the same run.

Prints figures; asserts nothing. Run: make bench  (or: source env.sh && python tests/benchmarks/bench_planner.py)
"""

from __future__ import annotations

import statistics
import time

import numpy as np
import toppra
import toppra.algorithm
import toppra.constraint

from merging_core.geodesic_path import GeodesicPath
from merging_core.planner import MergeSpec, plan_merge
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model

CASES = {
    "20 mm / 0.3 deg": ([20.0, -15.0, 10.0], [0.3, -0.2, 0.25]),
    "50 mm / 0.5 deg": ([50.0, -30.0, 20.0], [0.5, -0.4, 0.5]),
}
RUNS = 20
TOPPRA_GRID = 1001


def timed(function, runs: int = RUNS):
    times, result = [], None
    for _ in range(runs):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return result, statistics.median(times)


def toppra_duration(model, initial: Pose) -> float:
    path = GeodesicPath(model, initial, Pose.identity())
    s = np.linspace(0.0, 1.0, 101)
    spline = toppra.SplineInterpolator(s, path.axis_derivatives(s).position)
    v, a = model.axis_limit("v_max"), model.axis_limit("a_max")
    constraints = [
        toppra.constraint.JointVelocityConstraint(np.column_stack([-v, v])),
        toppra.constraint.JointAccelerationConstraint(np.column_stack([-a, a])),
    ]
    algorithm = toppra.algorithm.TOPPRA(
        constraints, spline, gridpoints=np.linspace(0, 1, TOPPRA_GRID), solver_wrapper="seidel"
    )
    trajectory = algorithm.compute_trajectory(0.0, 0.0)
    return float(trajectory.duration)


def main() -> None:
    toppra.setup_logging("WARNING")
    model = load_model(default_model_path())
    a_over_j = float(np.max(model.axis_limit("a_max") / model.axis_limit("j_max")))
    print(f"default scenario, {RUNS} runs each, median wall time; a_max/j_max = {a_over_j:.3f} s")
    header = f"{'case':<17}{'profile':<14}{'plan ms':>9}{'motion s':>10}{'/quintic':>10}{'/toppra':>9}{'target':>9}{'plan/toppra':>13}"
    print(header)
    for name, (millimetres, degrees) in CASES.items():
        initial = Pose.from_xyz_angles(np.array(millimetres) * 1e-3, np.radians(degrees))
        toppra_time, toppra_wall = timed(lambda initial=initial: toppra_duration(model, initial))
        quintic = plan_merge(model, MergeSpec(initial, Pose.identity(), "quintic")).plan.duration
        for profile in ("quintic", "time_optimal"):
            verified, wall = timed(
                lambda profile=profile, initial=initial: plan_merge(model, MergeSpec(initial, Pose.identity(), profile))
            )
            duration = verified.plan.duration
            target = (toppra_time + a_over_j) * 1.01
            print(
                f"{name:<17}{profile:<14}{wall * 1e3:>9.1f}{duration:>10.3f}{duration / quintic:>10.3f}"
                f"{duration / toppra_time:>9.3f}{target / toppra_time:>9.3f}{wall / toppra_wall:>13.3f}"
            )
        print(
            f"{name:<17}{'toppra (v,a)':<14}{toppra_wall * 1e3:>9.1f}{toppra_time:>10.3f}{toppra_time / quintic:>10.3f}{1.0:>9.3f}"
        )
    print(
        "target: time_optimal <= (toppra + a_max/j_max) * 1.01 (column 'target' as a ratio to toppra); "
        "<= 0.65 x quintic on the 50 mm case; plan/toppra < 1"
    )


if __name__ == "__main__":
    main()
