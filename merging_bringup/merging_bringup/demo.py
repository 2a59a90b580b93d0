"""merging-demo: the default merge of the fuselage section, planned and verified offline (no ROS graph yet).

Misalignment (20, -15, 10) mm and XYZ angles (0.3, -0.2, 0.25) deg, target the nominal pose, 10 mm docking
standoff along +x at 1 mm/s creep; both profiles, compared.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from merging_planner_node.planning.errors import PlanningError
from merging_planner_node.planning.plan_export import summary_text
from merging_planner_node.planning.planner import PROFILES, MergeSpec, plan_merge
from merging_planner_node.planning.pose import Pose
from merging_planner_node.planning.system_model import default_model_path, load_model

MISALIGNMENT_MM = (20.0, -15.0, 10.0)
MISALIGNMENT_DEG = (0.3, -0.2, 0.25)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="merging-demo", description=__doc__)
    parser.add_argument("--config", default=str(default_model_path()), help="system YAML")
    args = parser.parse_args(argv)
    model = load_model(args.config)
    initial = Pose.from_xyz_angles(np.array(MISALIGNMENT_MM) * 1e-3, np.radians(MISALIGNMENT_DEG))
    print(
        f"merging demo: part at {MISALIGNMENT_MM} mm, XYZ {MISALIGNMENT_DEG} deg -> nominal pose, 10 mm standoff on +x"
    )
    durations = {}
    for profile in PROFILES:
        spec = MergeSpec(initial, Pose.identity(), profile, standoff_distance=0.010, creep_speed=0.001)
        try:
            verified = plan_merge(model, spec)
        except PlanningError as error:
            print(f"{profile}: cannot plan (error {int(error.code)}): {error.message}", file=sys.stderr)
            return 1
        durations[profile] = verified.plan.duration
        print()
        print(summary_text(verified))
    ratio = durations["time_optimal"] / durations["quintic"]
    print(
        f"\ntime_optimal takes {ratio:.3f} x the paper's quintic ({durations['time_optimal']:.3f} s vs {durations['quintic']:.3f} s)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
