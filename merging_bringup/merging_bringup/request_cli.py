"""merging-request: ask the running cell's planner for a merge and print the plan; with --execute, execute it
through /execute_merge and show its progress.

Poses: position in mm and the rotations RX,RY,RZ in degrees about the fixed axes x, then y, then z (the paper's
ZXZ angles PSI,THETA,PHI with --angles zxz), or with --si position in m and a unit quaternion QX,QY,QZ,QW. Without
--initial the measured part pose is used.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from merging_core.cli_arguments import (
    add_pose_format_options,
    attach_signed_values,
    docking_axis,
    pose_help,
    pose_reader,
)
from merging_core.errors import PlanningError
from merging_core.plan_export import AXIS_TABLE_FIELDS, axis_table
from merging_core.pose import Pose
from merging_core.system_model import ConfigError, default_model_path, load_model
from merging_interfaces.action import ExecuteMerge
from merging_interfaces.msg import MergeRequest
from merging_interfaces.srv import PlanMerge
from merging_ros.conversions import pose_from_msg, pose_to_msg, seconds
from merging_ros.topics import EXECUTE_MERGE_ACTION, PLAN_MERGE_SERVICE

from .merge_client import MergeClient, progress_line


def build_request(args) -> PlanMerge.Request:
    """The request of the arguments (plan only: an execution goes through /execute_merge)."""
    parse = pose_reader(args)
    request = PlanMerge.Request()
    merge = request.request
    merge.use_measured_pose = args.initial is None
    if args.initial is not None:
        merge.initial_pose = pose_to_msg(parse(args.initial, "--initial"))
    model = load_model(args.config)
    nominal = Pose(model.nominal_position, model.nominal_rotation)
    merge.target_pose = pose_to_msg(nominal if args.target is None else parse(args.target, "--target"))
    merge.profile = args.profile
    merge.duration = args.duration
    merge.docking.standoff_distance = args.standoff * 1e-3
    merge.docking.axis.x, merge.docking.axis.y, merge.docking.axis.z = (float(v) for v in args.docking_axis)
    merge.docking.creep_speed = args.creep_speed * 1e-3
    merge.execute = False
    return request


def plan_table(plan) -> str:
    """A MergePlan's durations and axis peaks, as merging-plan prints them."""
    axes = {peak.joint_name: {name: getattr(peak, name) for name in AXIS_TABLE_FIELDS} for peak in plan.axis_peaks}
    lines = [
        f"{plan.message}: total {seconds(plan.duration):.3f} s "
        f"(align {plan.alignment_duration:.3f} s, dock {plan.docking_duration:.3f} s)",
        *axis_table(axes),
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="merging-request", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--initial", help=pose_help("the measured part pose"))
    parser.add_argument("--target", help=pose_help("the cell's nominal pose"))
    parser.add_argument("--config", default=str(default_model_path()), help="the cell's system YAML")
    parser.add_argument("--namespace", default="/", help="the cell's namespace (default /)")
    add_pose_format_options(parser)
    parser.add_argument("--profile", default=MergeRequest.PROFILE_TIME_OPTIMAL, choices=["quintic", "time_optimal"])
    parser.add_argument("--duration", type=float, default=0.0, help="alignment duration in s (0 = shortest)")
    parser.add_argument("--standoff", type=float, default=0.0, help="docking standoff in mm (0 = single phase)")
    parser.add_argument("--docking-axis", type=docking_axis, default=np.array([1.0, 0.0, 0.0]))
    parser.add_argument("--creep-speed", type=float, default=1.0, help="docking speed in mm/s")
    parser.add_argument("--execute", action="store_true", help="run the plan on the cell and show its progress")
    parser.add_argument("--timeout", type=float, default=30.0, help="s to wait for the planner")
    args = parser.parse_args(attach_signed_values(sys.argv[1:] if argv is None else argv))
    try:
        request = build_request(args)
    except PlanningError as error:
        print(f"merging-request: {error.message}", file=sys.stderr)
        return 2
    except ConfigError as error:
        print(f"merging-request: configuration error: {error}", file=sys.stderr)
        return 2
    client = MergeClient("merging_request", namespace=args.namespace)
    try:
        if not args.execute:
            client.wait_until(lambda: client.plan_client.service_is_ready(), args.timeout, PLAN_MERGE_SERVICE)
            plan = client.plan_merge(request, args.timeout)
            if not plan.success:
                print(f"refused (error {plan.error_code}): {plan.message}", file=sys.stderr)
                return 1
            print(plan_table(plan))
            return 0
        client.wait_until(lambda: client.execute_client.server_is_ready(), args.timeout, EXECUTE_MERGE_ACTION)
        _, result = client.start_merge(ExecuteMerge.Goal(request=request.request), args.timeout)
        target = pose_from_msg(request.request.target_pose, "--target")
        while not result.done():
            feedback, pose = client.feedback, client.part_pose
            if feedback is not None and pose is not None:
                status = feedback.status
                elapsed = status.progress * status.duration
                print(progress_line(elapsed, status.duration, pose, target, status.peak_internal_force), end="")
            time.sleep(0.1)
        print()
        executed = result.result().result
        if executed.plan.success:
            print(plan_table(executed.plan))
        if executed.error_code != ExecuteMerge.Result.SUCCESSFUL:
            print(f"not merged (error {executed.error_code}): {executed.error_string}", file=sys.stderr)
            return 1
        print(executed.error_string)
        return 0
    except TimeoutError as error:
        print(f"merging-request: {error}", file=sys.stderr)
        return 1
    finally:
        client.close()


if __name__ == "__main__":
    sys.exit(main())
