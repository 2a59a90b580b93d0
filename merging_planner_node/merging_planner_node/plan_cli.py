"""merging-plan: plan a merge offline from a system YAML and print/write the verified plan (no ROS needed)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from merging_core.cli_arguments import (
    add_pose_format_options,
    attach_signed_values,
    docking_axis,
    pose_help,
    pose_reader,
)
from merging_core.errors import PlanningError
from merging_core.plan_export import summary_text, write_csv, write_json
from merging_core.planner import PROFILES, MergeSpec, plan_merge
from merging_core.pose import Pose
from merging_core.system_model import ConfigError, default_model_path, load_model


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="merging-plan",
        description="Plan the alignment (and docking) of the part and verify it. Poses: position in mm and the "
        "rotations RX,RY,RZ in degrees about the fixed axes x, then y, then z; the paper's ZXZ angles with "
        "--angles zxz; or with --si, position in m and a unit quaternion. Output files are SI (m, m/s, m/s^2, N).",
    )
    parser.add_argument("--config", type=Path, help="system YAML (default: the shipped fuselage_section.yaml)")
    parser.add_argument("--initial", help=pose_help("the cell's nominal pose"))
    parser.add_argument("--target", help=pose_help("the cell's nominal pose"))
    add_pose_format_options(parser)
    parser.add_argument("--profile", choices=PROFILES, default="time_optimal")
    parser.add_argument("--duration", type=float, default=0.0, help="alignment duration in s (0 = shortest feasible)")
    parser.add_argument(
        "--standoff", type=float, default=0.0, help="docking standoff distance in mm (0 = single phase)"
    )
    parser.add_argument(
        "--docking-axis", type=docking_axis, default=np.array([1.0, 0.0, 0.0]), help="x|y|z|-x|-y|-z or DX,DY,DZ"
    )
    parser.add_argument("--creep-speed", type=float, default=1.0, help="docking speed of the part in mm/s")
    parser.add_argument("--format", choices=("csv", "json"), default="csv")
    parser.add_argument("--output", type=Path, help="file for the sampled plan (default: summary only)")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(attach_signed_values(sys.argv[1:] if argv is None else argv))
    try:
        model = load_model(args.config or default_model_path())
        parse = pose_reader(args)
        nominal = Pose(model.nominal_position, model.nominal_rotation)
        spec = MergeSpec(
            initial=nominal if args.initial is None else parse(args.initial, "--initial"),
            target=nominal if args.target is None else parse(args.target, "--target"),
            profile=args.profile,
            duration=args.duration,
            standoff_distance=args.standoff * 1e-3,
            docking_axis=args.docking_axis,
            creep_speed=args.creep_speed * 1e-3,
        )
        verified = plan_merge(model, spec)
    except ConfigError as error:
        print(f"merging-plan: configuration error: {error}", file=sys.stderr)
        return 2
    except PlanningError as error:
        print(f"merging-plan: cannot plan (error {int(error.code)}): {error.message}", file=sys.stderr)
        return 1
    if args.output:
        with args.output.open("w") as stream:
            (write_csv if args.format == "csv" else write_json)(verified, stream)
    print(summary_text(verified))
    if args.output:
        print(f"plan written to {args.output} ({args.format}, SI units)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
