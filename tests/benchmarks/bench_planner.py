"""Planner benchmark against TOPP-RA (PyPI toppra, benchmark only) doing the same work in the same run.

Per case, three tables:
1. the time scaling alone (time_optimal_scaling) vs TOPP-RA alone, on the grid that gives TOPP-RA's duration to
   1e-4 of its duration on a fine grid (v, a and the axis force limits, as this project's scaling);
2. the whole pipeline (plan_merge: scaling + 1 kHz verification of the executed reference) vs TOPP-RA plus the
   same verification of the same path's plan;
3. the motion time vs TOPP-RA(v, a, F) + a_max/j_max (the jerk allowance) and vs the paper's quintic.
Then the export and the verification of an hour-long creep: time and peak traced memory, CSV writing vs the
previous row-by-row csv.writer on the same rows. Prints figures; asserts nothing.
Run: make bench  (or: source env.sh && python tests/benchmarks/bench_planner.py)
"""

from __future__ import annotations

import csv
import dataclasses
import io
import statistics
import time
import tracemalloc
from pathlib import Path

import numpy as np
import toppra
import toppra.algorithm
import toppra.constraint
from toppra.constraint.linear_constraint import LinearConstraint

from merging_core.force_terms import force_terms
from merging_core.geodesic_path import GeodesicPath
from merging_core.plan_export import sample_header, sample_rows, write_csv
from merging_core.planner import MergeSpec, plan_merge
from merging_core.pose import Pose
from merging_core.shortest_scaling import time_optimal_scaling
from merging_core.system_model import default_model_path, load_model
from merging_core.verification import verify_plan

RUNS = 10
GRIDS = (26, 51, 101, 201, 401, 801)
FINE_GRID = 1601
DURATION_ACCURACY = 1e-4  # relative, for the grid TOPP-RA is timed on
ASYMMETRIC_CELL = Path(__file__).resolve().parents[1] / "asymmetric_cell.yaml"


class AxisForceConstraint(LinearConstraint):
    """|static + accel s_ddot + velocity s_dot^2| <= f_max on every axis, in TOPP-RA's canonical linear form, from
    this project's force terms at the grid points (the same force model as the planner's)."""

    def __init__(self, model, path: GeodesicPath):
        super().__init__()
        self.model, self.geodesic, self.identical = model, path, True
        f = model.axis_limit("f_max")
        self.dof = 12
        self.F, self.g = np.vstack([np.eye(12), -np.eye(12)]), np.concatenate([f, f])

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        terms = force_terms(self.model, self.geodesic, np.asarray(gridpoints))
        return terms.accel, terms.velocity, terms.static, self.F, self.g, None, None


def timed(function, runs: int = RUNS):
    times, result = [], None
    for _ in range(runs):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return result, statistics.median(times)


def toppra_duration(model, path: GeodesicPath, grid: int) -> float:
    s = np.linspace(0.0, 1.0, 101)
    spline = toppra.SplineInterpolator(s, path.axis_derivatives(s).position)
    v, a = model.axis_limit("v_max"), model.axis_limit("a_max")
    constraints = [
        toppra.constraint.JointVelocityConstraint(np.column_stack([-v, v])),
        toppra.constraint.JointAccelerationConstraint(np.column_stack([-a, a])),
        AxisForceConstraint(model, path),
    ]
    algorithm = toppra.algorithm.TOPPRA(
        constraints, spline, gridpoints=np.linspace(0, 1, grid), solver_wrapper="seidel"
    )
    return float(algorithm.compute_trajectory(0.0, 0.0).duration)


def accurate_grid(model, path: GeodesicPath) -> tuple[int, float]:
    """The coarsest grid whose TOPP-RA duration is within DURATION_ACCURACY of the fine grid's, and that duration."""
    fine = toppra_duration(model, path, FINE_GRID)
    for grid in GRIDS:
        duration = toppra_duration(model, path, grid)
        if abs(duration - fine) <= DURATION_ACCURACY * fine:
            return grid, duration
    return FINE_GRID, fine


def with_axes(model, **fields):
    """model with every axis' fields replaced (a sequence of 12 values, or one for all)."""

    def value(field, index):
        values = fields[field]
        return float(values[index]) if np.ndim(values) else float(values)

    positioners = tuple(
        dataclasses.replace(
            p,
            axes=tuple(
                dataclasses.replace(axis, **{f: value(f, 3 * i + k) for f in fields}) for k, axis in enumerate(p.axes)
            ),
        )
        for i, p in enumerate(model.positioners)
    )
    return dataclasses.replace(model, positioners=positioners)


def pose(millimetres, degrees) -> Pose:
    return Pose.from_xyz_angles(np.array(millimetres) * 1e-3, np.radians(degrees))


def cases():
    model = load_model(default_model_path())
    default = pose([20.0, -15.0, 10.0], [0.3, -0.2, 0.25])
    yield "20 mm / 0.3 deg", model, MergeSpec(default, Pose.identity())
    yield "50 mm / 0.5 deg", model, MergeSpec(pose([50.0, -30.0, 20.0], [0.5, -0.4, 0.5]), Pose.identity())
    yield "100 mm / 1 deg", model, MergeSpec(pose([100.0, -60.0, 40.0], [1.0, -0.5, 0.8]), Pose.identity())
    wide = with_axes(model, stroke_min=-1.0, stroke_max=1.0)
    yield "10 deg rotation", wide, MergeSpec(pose([30.0, 0.0, 0.0], [0.0, 0.0, 10.0]), Pose.identity())
    path = GeodesicPath(model, default, Pose.identity())
    static = np.abs(force_terms(model, path, np.linspace(0.0, 1.0, 401)).static).max(axis=0)
    f_max = model.axis_limit("f_max").copy()
    f_max[2::3] = static[2::3] + 5.0  # 5 N above the largest static load of each z axis
    yield "force-binding (z +5 N)", with_axes(model, f_max=f_max), MergeSpec(default, Pose.identity())
    docking = MergeSpec(default, Pose.identity(), standoff_distance=0.005, creep_speed=0.002)
    docking = dataclasses.replace(docking, docking_axis=np.array([-1.0, 0.0, 0.0]))
    yield "docking (5 mm at 2 mm/s)", model, docking
    asymmetric = load_model(ASYMMETRIC_CELL)
    nominal = Pose(asymmetric.nominal_position, asymmetric.nominal_rotation)
    offset = Pose(nominal.position + np.array([0.02, -0.015, 0.01]), default.rotation * nominal.rotation)
    yield "asymmetric cell", asymmetric, MergeSpec(offset, nominal)


def case_row(name: str, model, spec: MergeSpec) -> str:
    """One case's line of the three tables."""
    a_over_j = float(np.max(model.axis_limit("a_max") / model.axis_limit("j_max")))
    verified = plan_merge(model, spec)
    align = next(segment for segment in verified.plan.segments if segment.phase == "align")
    path = align.path
    grid, toppra_time = accurate_grid(model, path)
    _, toppra_wall = timed(lambda: toppra_duration(model, path, grid))
    _, scaling_wall = timed(lambda: time_optimal_scaling(model, path))
    _, pipeline_wall = timed(lambda: plan_merge(model, spec))
    _, verification_wall = timed(lambda: verify_plan(verified.plan))
    quintic = plan_merge(model, dataclasses.replace(spec, profile="quintic")).plan
    motion = align.duration
    quintic_align = next(s for s in quintic.segments if s.phase == "align").duration
    return (
        f"{name:<26}{grid:>5}{scaling_wall * 1e3:>11.2f}{toppra_wall * 1e3:>10.2f}{scaling_wall / toppra_wall:>7.3f}"
        f"{pipeline_wall * 1e3:>12.1f}{(toppra_wall + verification_wall) * 1e3:>16.1f}"
        f"{pipeline_wall / (toppra_wall + verification_wall):>7.3f}{motion:>10.3f}"
        f"{motion / (toppra_time + a_over_j):>14.4f}{motion / quintic_align:>9.4f}"
    )


def main() -> None:
    toppra.setup_logging("WARNING")
    print(f"median of {RUNS} runs; TOPP-RA (seidel) on the coarsest grid of {GRIDS} within {DURATION_ACCURACY:g}")
    print(
        f"{'case':<26}{'grid':>5}{'scaling ms':>11}{'toppra ms':>10}{'ratio':>7}{'pipeline ms':>12}"
        f"{'toppra+verif ms':>16}{'ratio':>7}{'motion s':>10}{'/(toppra+a/j)':>14}{'/quintic':>9}"
    )
    for name, model, spec in cases():
        print(case_row(name, model, spec))
    print(
        "motion: the alignment phase (docking creeps at its set speed); targets: /(toppra+a/j) <= 1.01, /quintic <= 1"
    )
    export_and_long_plans()


def old_csv(verified) -> str:
    """The previous export: csv.writer over every row, repr of every value (the peer of write_csv)."""
    rows = np.concatenate(list(sample_rows(verified)))
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(sample_header(verified))
    writer.writerows([[repr(float(v)) for v in row] for row in rows])
    return buffer.getvalue()


def export_and_long_plans() -> None:
    model = load_model(default_model_path())
    verified = plan_merge(model, MergeSpec(pose([20.0, -15.0, 10.0], [0.3, -0.2, 0.25]), Pose.identity()))

    def new_csv() -> str:
        buffer = io.StringIO()
        write_csv(verified, buffer)
        return buffer.getvalue()

    old_text, old_wall = timed(lambda: old_csv(verified), 3)
    new_text, new_wall = timed(new_csv, 3)
    same = np.array_equal(*(np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1) for text in (old_text, new_text)))
    _, sampling = timed(lambda: list(sample_rows(verified)), 3)
    print(
        f"CSV of the default plan ({len(new_text) / 1e6:.1f} MB): {new_wall * 1e3:.0f} ms against "
        f"{old_wall * 1e3:.0f} ms for csv.writer (ratio {new_wall / old_wall:.3f}); both sample the plan in "
        f"{sampling * 1e3:.0f} ms, the writing alone: ratio {(new_wall - sampling) / (old_wall - sampling):.3f}; "
        f"the same doubles: {same}"
    )
    for hours in (0.1, 1.0):
        creep = 1e-5  # m/s
        spec = MergeSpec(
            pose([2.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            Pose.identity(),
            standoff_distance=creep * hours * 3600.0,
            creep_speed=creep,
            docking_axis=np.array([1.0, 0.0, 0.0]),
        )
        started = time.perf_counter()
        long_plan = plan_merge(model, spec)
        wall = time.perf_counter() - started
        tracemalloc.start()  # a second run: tracing slows the first one's clock
        plan_merge(model, spec)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        print(
            f"creep of {long_plan.plan.duration:.0f} s: planned and verified at 1 kHz in {wall:.2f} s "
            f"(target < 10 s), peak traced memory {peak / 1e6:.0f} MB (< 200 MB; {long_plan.report.sample_count} "
            "samples)"
        )


if __name__ == "__main__":
    main()
