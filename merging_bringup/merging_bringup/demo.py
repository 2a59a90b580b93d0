"""merging-demo: bring the simulated cell up, merge the default scenario, record it, report it, shut down.

The part starts misaligned by (20, -15, 10) mm and XYZ angles (0.3, -0.2, 0.25) deg; the planner starts from the
measured part pose, aligns to a 5 mm standoff on -x of the nominal pose, then docks along +x at 2 mm/s.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import sys
import threading
import time
from datetime import datetime
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from merging_core.canopen_config import DriveProfile
from merging_core.goal_tolerance import GoalTolerance
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_interfaces.action import ExecuteMerge
from merging_interfaces.msg import MergeRequest
from merging_interfaces.srv import PlanMerge
from merging_panel import DEFAULT_PORT as PANEL_PORT
from merging_ros.backends import DEFAULT_BACKEND, Backend
from merging_ros.conversions import pose_to_msg, seconds
from merging_ros.dds_environment import dds_environment
from merging_sim.sim_faults import CANOPEN_FAULTS

from .bag_recover import recover
from .injection import PROCESS_FAULTS, Injection, drive_faults, parse_injection
from .injection import __doc__ as injection_doc
from .merge_client import MergeClient, progress_line
from .processes import System
from .report import write_report

MISALIGNMENT_MM = (20.0, -15.0, 10.0)
MISALIGNMENT_DEG = (0.3, -0.2, 0.25)
SETTLE_TIME = 2.0  # s after the planned end
# s after a coordinated stop's ramp start that the cell is still recorded, the merge's result in or not: an axis
# whose loop lags behind the ramp comes to rest at its own pace meanwhile, and the bag shows it at rest
STOP_RECORDED = 3.0
# s of the present recorded from the part and every positioner after a silenced simulated cell resumes: it catches
# the silence up at once, its cia402 drives answer the SYNCs again some SYNCs later
RESUMED_RECORDED = 0.5
CALIBRATION_ERROR_MM = 0.5  # the simulated cell's calibration errors with --measured, per coordinate (estimate)
MEASURED_TIMEOUT = 120.0  # s for a measured merge (a move and its measurement take ~5 s each)
ROS_LOG_LINE = re.compile(r"^\[(\w+)\] \[([0-9.]+)\] (.*)$")  # rcutils' default console format: [LEVEL] [stamp] ...


def merge_request(profile: str, standoff: float, creep_speed: float) -> PlanMerge.Request:
    request = PlanMerge.Request()
    merge = request.request
    merge.use_measured_pose = True
    merge.profile = profile
    merge.docking.standoff_distance = standoff
    merge.docking.axis.x = 1.0
    merge.docking.creep_speed = creep_speed
    merge.execute = True
    return request


def run_injections(system: System, injections: list[Injection], elapsed: float, done: set[str]) -> None:
    """Carry out the process faults whose time has come (stall and lag act inside the simulated drives); a pause
    is resumed by a timer after its duration."""
    for injection in injections:
        key = f"{injection.kind}:{injection.target}"
        if injection.kind in PROCESS_FAULTS and elapsed >= injection.time and key not in done:
            process = system.node(injection.target).process
            process.send_signal(signal.SIGKILL if injection.kind == "kill" else signal.SIGSTOP)
            if injection.kind == "pause":
                threading.Timer(injection.duration, process.send_signal, (signal.SIGCONT,)).start()
            done.add(key)
            print(f"\ninjected {key} at t = {elapsed:.2f} s")


def log_warnings(log_dir: Path, limit: int = 16) -> list[str]:
    """The nodes' warnings and errors, in time order, as 'process: line' (the newest limit of them)."""
    found = []
    for log in sorted(log_dir.glob("*.log")):
        for line in log.read_text(errors="replace").splitlines():
            match = ROS_LOG_LINE.match(line)
            if match and match.group(1) in ("WARN", "ERROR", "FATAL"):
                found.append((float(match.group(2)), f"{log.stem}: {match.group(1)} {match.group(3)}"))
    return [line for _, line in sorted(found)[-limit:]]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="merging-demo", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--config", default=str(default_model_path()), help="system YAML")
    parser.add_argument("--profile", default=MergeRequest.PROFILE_TIME_OPTIMAL, choices=["quintic", "time_optimal"])
    parser.add_argument("--bags", default="bags", type=Path, help="folder for the recorded bags")
    parser.add_argument("--inject", action="append", default=[], metavar="FAULT", help=injection_doc)
    parser.add_argument(
        "--backend",
        default=DEFAULT_BACKEND.value,
        choices=[b.value for b in Backend],
        help="how the drivers reach the drives: sim (ROS topics) or cia402 (CANopen on emulated buses)",
    )
    parser.add_argument(
        "--drive-profile",
        default="",
        choices=["", *(p.value for p in DriveProfile)],
        help="cia402: table (the trajectory buffered in this project's drives) or csp (cyclic synchronous position, "
        "emulated standard drives from a vendor EDS); default: the system file's canopen.profile",
    )
    parser.add_argument(
        "--measured",
        action="store_true",
        help="measure and correct: the simulated cell off its YAML by calibration errors, a laser tracker, the pose "
        "estimator, and /execute_merge in measured mode",
    )
    parser.add_argument(
        "--calibration-error", type=float, default=CALIBRATION_ERROR_MM, help="mm, with --measured (per coordinate)"
    )
    parser.add_argument("--seed", type=int, help="of the calibration errors and the tracker's noise (default: random)")
    parser.add_argument("--block-target", action="append", default=[], help="a target the tracker cannot see")
    parser.add_argument("--panel", action="store_true", help="start the operator panel (merging-panel) with the cell")
    parser.add_argument("--panel-port", type=int, default=PANEL_PORT, help="its port on 127.0.0.1")
    return parser


def resume_silenced(client: MergeClient, system: System, injections: list[Injection], injected: set[str]) -> bool:
    """SIGCONT to every silenced process while the cell is still recorded; a silenced simulated cell catches up in
    simulated time what its drives did meanwhile (they hold on to their authority and the stop they were told), and
    the cell is recorded until the part and every positioner show RESUMED_RECORDED s of the present, so the bag
    shows the stop that the silence caused. True when a process was resumed."""
    silenced = [i for i in injections if i.kind == "silence" and f"{i.kind}:{i.target}" in injected]
    if not silenced:
        return False
    resumed_at = client.now()
    for injection in silenced:
        system.node(injection.target).process.send_signal(signal.SIGCONT)
        print(f"resumed {injection.target}")
    if any(i.target == "part_sim" for i in silenced):
        shown = resumed_at + RESUMED_RECORDED

        def caught_up() -> bool:
            pose = client.part_pose_msg
            if pose is None or len(client.joint_state_stamps) < len(system.model.positioners):
                return False
            return min(*client.joint_state_stamps.values(), seconds(pose.header.stamp)) >= shown

        client.wait_until(caught_up, 30.0, f"every positioner's joint_states {RESUMED_RECORDED} s after the resume")
    return True


def execute_and_watch(
    client: MergeClient,
    system: System,
    goal: ExecuteMerge.Goal,
    injections: list[Injection],
    killed: set[str],
    target: Pose,
) -> int:
    """Execute the merge through /execute_merge, inject the faults on time, show the progress, and judge the
    outcome from the cell's own evidence (measured pose, announced stops): 0 when it is the expected one. killed:
    the processes the injections kill (their end is no crash)."""
    injected: set[str] = set()
    _, result = client.start_merge(goal)
    client.wait_until(lambda: client.feedback is not None or result.done(), 30.0, "the merge's first feedback")
    if client.feedback is None:
        refused = result.result().result
        print(f"the planner refused (error {refused.plan.error_code}): {refused.error_string}", file=sys.stderr)
        return 1
    start, duration = seconds(client.feedback.status.start_time), client.feedback.status.duration
    print(f"plan of {duration:.2f} s verified; trajectories start at t = 0")
    end = start + duration + SETTLE_TIME  # also when the planner is gone (kill:planner) and no result comes

    def progress() -> str:
        return progress_line(client.now() - start, duration, client.part_pose, target, client.peak_internal_force)

    resumed = False
    while not (result.done() and client.path_stop is None) and client.now() < end:
        if result.done() and not resumed:  # a stop: the merge is over, the cell recorded until end
            resumed = True
            if resume_silenced(client, system, injections, injected):
                break  # a silenced simulated cell has caught the stop up: what it shows after that is its own
        run_injections(system, injections, client.now() - start, injected)
        if system.crashed(killed):
            raise RuntimeError(f"node process(es) ended early: {system.crashed(killed)}")
        if client.path_stop is not None:
            end = min(end, seconds(client.path_stop.header.stamp) + STOP_RECORDED)
        print(progress(), end="")
        time.sleep(0.1)
    print(progress())
    if not resumed:
        resume_silenced(client, system, injections, injected)
    if result.done():
        executed = result.result().result
        print(f"{executed.plan.message}; {executed.error_string}")
    position_error, angle_error = client.part_pose.distance_to(target)
    within = GoalTolerance().holds(position_error, angle_error)
    print(
        f"final part pose error {position_error * 1e3:.4f} mm, {np.degrees(angle_error):.6f} deg "
        f"({'within' if within else 'OUTSIDE'} {GoalTolerance().label()})"
    )
    stop = client.path_stop
    if stop is not None:
        print(f"coordinated stop at t = {seconds(stop.header.stamp) - start:.3f} s by {stop.origin}: {stop.reason}")
    expect_stop = any(i.stops_the_merge(system.model.supervision.heartbeat_timeout) for i in injections)
    return 0 if (stop is not None if expect_stop else within and stop is None) else 1


def execute_measured(client: MergeClient, goal: ExecuteMerge.Goal, target: Pose, tolerance: GoalTolerance) -> int:
    """Measure and correct through /execute_merge; print every move with what was measured after it and the
    ground truth (the simulation's part pose, which the measured mode never reads); 0 when the ground truth ends
    within tolerance."""
    goal.measured, goal.max_corrections = True, -1
    _, result = client.start_merge(goal)
    client.wait_until(result.done, MEASURED_TIMEOUT, "the measured merge's result")
    executed = result.result().result
    for iteration in executed.iterations:
        estimate = iteration.measured
        print(
            f"move {iteration.iteration}: correction {iteration.correction * 1e3:.4f} mm; measured "
            f"{iteration.position_error * 1e3:.4f} mm, {np.degrees(iteration.orientation_error):.5f} deg from the "
            f"target (sigma {estimate.position_sigma * 1e6:.1f} um, {len(estimate.targets)} targets"
            + (f", rejected {list(estimate.rejected)}" if estimate.rejected else "")
            + ")"
        )
    print(executed.error_string)
    position_error, angle_error = client.part_pose.distance_to(target)
    within = tolerance.holds(position_error, angle_error)
    print(
        f"ground truth: {position_error * 1e3:.4f} mm, {np.degrees(angle_error):.6f} deg from the target "
        f"({'within' if within else 'OUTSIDE'} {tolerance.label()})"
    )
    return 0 if within and executed.error_code == ExecuteMerge.Result.SUCCESSFUL else 1


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    os.environ.update(dds_environment(os.environ))
    os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
    model = load_model(args.config)
    nominal = Pose(model.nominal_position, model.nominal_rotation)
    initial = Pose(
        nominal.position + np.array(MISALIGNMENT_MM) * 1e-3,
        Rotation.from_euler("xyz", MISALIGNMENT_DEG, degrees=True) * nominal.rotation,
    )
    run = datetime.utcnow().strftime("merge_%Y%m%d_%H%M%S")
    log_dir = args.bags.resolve() / f"{run}_logs"
    process_names = ["recorder", "part_sim", "planner"] + [f"driver_{p.name}" for p in model.positioners]
    try:
        positioners = [p.name for p in model.positioners]
        injections = [parse_injection(text, model.joint_names, process_names, positioners) for text in args.inject]
        canopen_only = [i for i in injections if i.kind in CANOPEN_FAULTS and args.backend != Backend.CIA402]
        if canopen_only:
            raise ValueError(f"--inject {canopen_only[0].kind}:{canopen_only[0].target} needs --backend cia402")
        if args.drive_profile and args.backend != Backend.CIA402:
            raise ValueError(f"--drive-profile {args.drive_profile} needs --backend cia402")
    except ValueError as error:
        print(f"merging-demo: {error}", file=sys.stderr)
        return 2
    log_dir.mkdir(parents=True)
    seed = args.seed if args.seed is not None else int.from_bytes(os.urandom(4), "little")
    system = System(
        model, args.config, initial, args.bags.resolve(), run, log_dir, drive_faults(injections), args.backend,
        drive_profile=args.drive_profile,
        panel_port=args.panel_port if args.panel else None,
        measured=args.measured, calibration_error=args.calibration_error * 1e-3 if args.measured else 0.0,
        seed=seed, blocked_targets=tuple(args.block_target),
    )  # fmt: skip
    print(
        f"merging demo: part at {MISALIGNMENT_MM} mm, XYZ {MISALIGNMENT_DEG} deg from the nominal pose; "
        f"ROS_DOMAIN_ID {os.environ['ROS_DOMAIN_ID']}"
    )
    print(f"starting {len(system.nodes)} node processes (logs in {log_dir}) ...")
    system.start()
    client = None
    outcome = 1
    killed = {i.target for i in injections if i.kind == "kill"}
    try:
        client = MergeClient(positioners=[p.name for p in model.positioners])
        client.wait_ready([p.name for p in model.positioners])
        if system.panel_address is not None:
            print(f"operator panel: {system.panel_address}")
        print("system ready; executing the merge from the measured part pose")
        goal = ExecuteMerge.Goal(request=merge_request(args.profile, 0.005, 0.002).request)
        goal.request.target_pose = pose_to_msg(nominal)
        if args.measured:
            metrology = model.metrology
            print(
                f"measured: calibration errors up to {args.calibration_error:g} mm (seed {seed}); tolerance "
                f"{metrology.goal_position_tolerance * 1e3:g} mm / {np.degrees(metrology.goal_orientation_tolerance):g} deg"
            )
            tolerance = GoalTolerance(metrology.goal_position_tolerance, metrology.goal_orientation_tolerance)
            outcome = execute_measured(client, goal, nominal, tolerance)
        else:
            outcome = execute_and_watch(client, system, goal, injections, killed, nominal)
    finally:
        if client is not None:
            client.close()
        codes = system.stop()
        unclean = {name: code for name, code in codes.items() if code != 0 and name not in killed}
        if unclean:
            print(f"unclean exits: {unclean} (logs in {log_dir})", file=sys.stderr)
            outcome = 1
    if "recorder" in killed:
        recover(system.bag_directory)
        print("recorder was killed: bag recovered with merging-bag-recover")
    if outcome != 0:
        print("the nodes' warnings and errors:\n" + "\n".join(f"  {line}" for line in log_warnings(log_dir)))
    report = write_report(system.bag_directory, args.config)
    print(f"bag:    {system.bag_directory}" + (" (CAN logs in can/)" if args.backend == Backend.CIA402 else ""))
    print(f"report: {report}")
    return outcome


if __name__ == "__main__":
    sys.exit(main())
