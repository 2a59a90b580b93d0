"""planner_node: offers /plan_merge, publishes the four positioner trajectories with one common start time."""

from __future__ import annotations

import contextlib
import copy
import math
import threading
import time

import numpy as np
from geometry_msgs.msg import Pose as PoseMsg
from geometry_msgs.msg import PoseStamped
from rclpy.action import ActionServer, CancelResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from merging_core.errors import ErrorCode, PlanningError
from merging_core.goal_tolerance import GoalTolerance
from merging_core.measured_correction import axes_pose, commanded_target
from merging_core.planner import plan_merge
from merging_core.pose import Pose
from merging_core.system_model import ConfigError, default_model_path, load_model
from merging_core.verification import POINT_PERIOD
from merging_interfaces.action import ExecuteMerge
from merging_interfaces.msg import (
    AlignmentIteration,
    BallJointForces,
    DockingApproach,
    MergePlan,
    PathStop,
    PlanMergeEvent,
    PoseEstimate,
)
from merging_interfaces.srv import PlanMerge
from merging_ros.conversions import pose_from_msg, pose_to_msg, seconds, time_msg
from merging_ros.diagnostics import OK, WARN, DiagnosticsReporter
from merging_ros.listener import Listener
from merging_ros.node_runner import DrainingMultiThreadedExecutor, GracefulNode, poll_until, run_node
from merging_ros.parameters import NodeParameter, declare_parameters
from merging_ros.topics import (
    ALIGNMENT_ITERATIONS_TOPIC,
    BALL_JOINT_FORCES_TOPIC,
    EXECUTE_MERGE_ACTION,
    JOINT_STATES_TOPIC,
    JOINT_TRAJECTORY_TOPIC,
    PART_POSE_TOPIC,
    PATH_STOP_TOPIC,
    PLAN_EVENTS_TOPIC,
    PLAN_MERGE_SERVICE,
    POSE_ESTIMATE_TOPIC,
    SERVICE_QOS,
    STATE_QOS,
    TRAJECTORY_QOS,
    positioner_topic,
)

from .merge_execution import MergeExecution
from .plan_messages import plan_to_msg, spec_from_request

FEEDBACK_PERIOD = 0.1  # s
DIAGNOSTICS_CHECK = 0.2  # s between looks at the planner's state (published at 1 Hz and on a change of level)
CONNECT_WAIT = 5.0  # s a request waits for the part pose and the drivers (discovery after a start takes seconds)
POLL_INTERVAL = 0.01  # s; the subscriptions' callbacks run on the listener's thread
RESULT_KEPT = 60.0  # s a finished goal's result stays fetchable (rclpy keeps each plan 900 s by default)
EVENT_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
ESTIMATE_WAIT = 15.0  # s a measured merge waits at its start for a valid pose (the estimator starting up)
MEASUREMENT_WAIT = 5.0  # s beyond the averaging window a measured merge waits for a pose measured after a move


PARAMETERS = (
    NodeParameter("system_file", str(default_model_path()), "the cell's system YAML"),
    NodeParameter(
        "start_delay",
        2.0,
        "s between the answer and the trajectories' common start: delivery (DDS stalls of ~0.6 s were seen here under "
        "load), the drives' table download, and the drivers' readiness check 0.3 s before the start",
    ),
    NodeParameter(
        "point_period",
        POINT_PERIOD,
        "s, longest interval between trajectory points (also placed at every jerk switch; the verification checks "
        "the drivers' interpolation of exactly these points)",
    ),
)


class PlannerNode(GracefulNode):
    def __init__(self):
        super().__init__("merging_planner")
        parameters = declare_parameters(self, PARAMETERS)
        self.model = load_model(parameters.system_file)
        self.start_delay = float(parameters.start_delay)
        self.point_period = float(parameters.point_period)
        self._part_pose: PoseStamped | None = None  # the newest /part/pose, replaced whole: pose and stamp agree
        # One merge at a time: an execution is refused with BUSY while one is planned or has not ended.
        self._schedule_lock = threading.Lock()
        self._planning_execution = False
        self._execution: MergeExecution | None = None
        # Shutdown: long-running callbacks end early; run_node spins until no callback is in flight.
        self._closing = threading.Event()
        self._in_flight = 0
        self._in_flight_lock = threading.Lock()
        self.trajectory_publishers = [
            self.create_publisher(JointTrajectory, positioner_topic(p.name, JOINT_TRAJECTORY_TOPIC), TRAJECTORY_QOS)
            for p in self.model.positioners
        ]
        self.event_publisher = self.create_publisher(PlanMergeEvent, PLAN_EVENTS_TOPIC, EVENT_QOS)
        # what the cell reports, at its rates (joint_states 4 x 50 Hz, part pose and forces 100 Hz): on a listener
        self.listener = Listener(f"{self.get_name()}_listener")
        self.listener.subscribe(PoseStamped, PART_POSE_TOPIC, self._on_part_pose, 10)
        self.create_service(PlanMerge, PLAN_MERGE_SERVICE, self._on_plan_merge, qos_profile=SERVICE_QOS)
        self._joint_states = [None] * len(self.model.positioners)  # each driver's newest JointState
        for index, positioner in enumerate(self.model.positioners):
            topic = positioner_topic(positioner.name, JOINT_STATES_TOPIC)
            self.listener.subscribe(JointState, topic, self._joint_state_callback(index), 10)
        self._estimate: PoseEstimate | None = None  # the pose estimator's newest (measured mode)
        self.listener.subscribe(PoseEstimate, POSE_ESTIMATE_TOPIC, self._on_estimate, STATE_QOS)
        self.iteration_publisher = self.create_publisher(AlignmentIteration, ALIGNMENT_ITERATIONS_TOPIC, EVENT_QOS)
        self.stop_publisher = self.create_publisher(PathStop, PATH_STOP_TOPIC, 10)
        self.listener.subscribe(PathStop, PATH_STOP_TOPIC, self._on_path_stop, 10)
        self.listener.subscribe(BallJointForces, BALL_JOINT_FORCES_TOPIC, self._on_forces, 10)
        self.listener.start()
        ActionServer(
            self,
            ExecuteMerge,
            EXECUTE_MERGE_ACTION,
            self._execute,
            cancel_callback=lambda _: CancelResponse.ACCEPT,
            callback_group=ReentrantCallbackGroup(),
            result_timeout=RESULT_KEPT,
        )
        self.diagnostics = DiagnosticsReporter(self, "planner")
        self._counts = {"plans": 0, "refusals": 0}
        self._last_planning_time = 0.0
        self._last_merge = ("", OK)  # the newest execution's outcome and its level
        self.create_timer(DIAGNOSTICS_CHECK, self._report_diagnostics)
        self.get_logger().info(f"ready: {PLAN_MERGE_SERVICE} for {len(self.model.positioners)} positioners")

    def _report_diagnostics(self) -> None:
        """WARN after a merge that did not end at its target (until the next one does), else OK."""
        outcome, level = self._last_merge
        executing = self._execution is not None and self._now() < self._execution.end
        self.diagnostics.update(
            level,
            ("merging" if executing else "ready") + (f"; last merge: {outcome}" if outcome else ""),
            {
                "executing": executing,
                "plans": self._counts["plans"],
                "refusals": self._counts["refusals"],
                "last_planning_time_s": f"{self._last_planning_time:.4f}",
            },
        )

    def _on_part_pose(self, msg: PoseStamped) -> None:
        self._part_pose = msg

    def _on_plan_merge(self, request: PlanMerge.Request, response: PlanMerge.Response) -> PlanMerge.Response:
        with self._callback_in_flight():
            response.plan, _ = self._plan(request.request, GoalTolerance())
        return response

    @contextlib.contextmanager
    def _callback_in_flight(self):
        with self._in_flight_lock:
            self._in_flight += 1
        try:
            yield
        finally:
            with self._in_flight_lock:
                self._in_flight -= 1

    def _wait(self, condition, timeout: float):
        """poll_until that gives up as soon as the node is shutting down."""
        return poll_until(lambda: condition() or self._closing.is_set(), timeout, POLL_INTERVAL) and condition()

    def _reserve_execution(self) -> None:
        """Claim the cell for one merge, or refuse with BUSY while another is being planned or executing."""
        with self._schedule_lock:
            running = self._execution is not None and self._now() < self._execution.end
            if self._planning_execution or running:
                left = (
                    "being planned" if self._planning_execution else f"{self._execution.end - self._now():.1f} s left"
                )
                raise PlanningError(ErrorCode.BUSY, f"another merge is executing ({left}); one merge at a time")
            self._planning_execution = True

    def _release_execution(self, execution: MergeExecution | None) -> None:
        with self._schedule_lock:
            self._planning_execution = False
            if execution is not None:
                self._execution = execution

    def _plan(self, merge, tolerance: GoalTolerance, start=None) -> tuple[MergePlan, MergeExecution | None]:
        """Plan one request, and with merge.execute start executing it (the one execution path of /plan_merge and
        /execute_merge); every call is also published as a PlanMergeEvent. start: (pose, axis offset) to plan from
        instead of the request's (a measured merge plans from where the axes are, merging_core.measured_correction)."""
        started = time.perf_counter()
        execution = None
        reserved = False
        try:
            if merge.execute:
                self._reserve_execution()
                reserved = True
            offset = None
            if start is not None:
                initial, offset = start
            elif merge.use_measured_pose:
                self._wait(lambda: self._part_pose is not None, CONNECT_WAIT)
                measured = self._part_pose
                if measured is None:
                    raise PlanningError(
                        ErrorCode.NO_MEASURED_POSE,
                        f"use_measured_pose is set but no /part/pose received within {CONNECT_WAIT:.0f} s",
                    )
                initial = pose_from_msg(measured.pose, "measured part pose")
            else:
                initial = pose_from_msg(merge.initial_pose, "initial_pose")
            if merge.execute:
                self._wait(lambda: not self._unconnected_drivers(), CONNECT_WAIT)
                missing = self._unconnected_drivers()
                if missing:
                    raise PlanningError(
                        ErrorCode.DRIVERS_UNAVAILABLE,
                        f"no axis driver connected to the trajectory of {missing} within {CONNECT_WAIT:.0f} s",
                    )
            verified = plan_merge(self.model, spec_from_request(merge, initial), point_period=self.point_period)
            if offset is not None:
                check_stroke_with_offset(self.model, verified, offset)
            start_ns = self.get_clock().now().nanoseconds + round(self.start_delay * 1e9) if merge.execute else 0
            plan = plan_to_msg(verified, time_msg(start_ns), offset)
            if merge.execute:
                execution = MergeExecution(verified, plan, tolerance)
                for publisher, trajectory in zip(self.trajectory_publishers, plan.trajectories, strict=True):
                    publisher.publish(trajectory)
                self._release_execution(execution)
                reserved = False
        except PlanningError as error:
            plan = MergePlan(success=False, error_code=int(error.code), message=error.message)
        except ConfigError as error:
            plan = MergePlan(success=False, error_code=MergePlan.INTERNAL_ERROR, message=str(error))
        finally:
            if reserved:
                self._release_execution(None)
        event = PlanMergeEvent(request=merge, plan=plan, planning_time=time.perf_counter() - started)
        self._counts["plans" if plan.success else "refusals"] += 1
        self._last_planning_time = event.planning_time
        event.header.stamp = self.get_clock().now().to_msg()
        self.event_publisher.publish(event)
        if plan.success:
            self.get_logger().info(f"{PLAN_MERGE_SERVICE}: {plan.message}")
        else:
            self.get_logger().warning(f"{PLAN_MERGE_SERVICE} refused: {plan.message}")
        return plan, execution

    def _unconnected_drivers(self) -> list[str]:
        """Positioners whose trajectory topic has no axis driver subscribing, or a subscriber the graph knows of
        that this publisher has not matched yet (a trajectory published before matching would be lost to it)."""
        names, cell = [], self.get_namespace().rstrip("/")
        for positioner, publisher in zip(self.model.positioners, self.trajectory_publishers, strict=True):
            subscribers = self.get_subscriptions_info_by_topic(publisher.topic_name)
            # its own driver: peers subscribe to every trajectory too (to design stops of all 12 axes)
            connected = any(
                s.node_name == "axis_driver" and s.node_namespace == f"{cell}/{positioner.name}" for s in subscribers
            )
            if not connected or publisher.get_subscription_count() < len(subscribers):
                names.append(positioner.name)
        return names

    def _on_forces(self, msg: BallJointForces) -> None:
        execution = self._execution
        if execution is not None:
            execution.on_internal_force(msg.peak_internal_force)

    def _joint_state_callback(self, index: int):
        def store(msg: JointState) -> None:
            self._joint_states[index] = msg

        return store

    def _on_path_stop(self, msg: PathStop) -> None:
        execution = self._execution
        if msg.path_deceleration > 0.0 and execution is not None:  # a request carries no ramp: not yet a stop
            execution.on_path_stop(msg)

    def _execute(self, goal_handle) -> ExecuteMerge.Result:
        with self._callback_in_flight():
            return self._execute_goal(goal_handle)

    def _execute_goal(self, goal_handle) -> ExecuteMerge.Result:
        """Plan, execute, report progress at 10 Hz; cancel or a driver's stop ends in a coordinated stop."""
        goal = goal_handle.request
        result = ExecuteMerge.Result()
        try:
            tolerance = GoalTolerance.requested(goal.goal_position_tolerance, goal.goal_orientation_tolerance)
        except ValueError as error:
            result.error_code, result.error_string = ExecuteMerge.Result.INVALID_GOAL, str(error)
            goal_handle.abort()
            return result
        if goal.measured:
            return self._execute_measured(goal_handle, goal, result)
        merge = copy.copy(goal.request)
        merge.execute = True
        result.plan, execution = self._plan(merge, tolerance)
        if execution is None:
            busy = result.plan.error_code == MergePlan.BUSY
            result.error_code = ExecuteMerge.Result.BUSY if busy else ExecuteMerge.Result.INVALID_GOAL
            result.error_string = result.plan.message
            goal_handle.abort()
            return result
        if not self._follow(goal_handle, execution):
            return self._shutting_down(goal_handle, result)
        part_pose = self._part_pose
        result.final_pose = part_pose.pose if part_pose is not None else PoseMsg()
        result.error_code, result.error_string, result.position_error, result.orientation_error = execution.outcome(
            self._measured(part_pose)
        )
        result.peak_internal_force = execution.peak_internal_force
        succeeded = result.error_code == ExecuteMerge.Result.SUCCESSFUL
        self._last_merge = (result.error_string, OK if succeeded else WARN)
        if succeeded:
            goal_handle.succeed()
        elif execution.cancel_requested and execution.path_stop is not None:
            goal_handle.canceled()
        else:
            goal_handle.abort()
        return result

    def _follow(self, goal_handle, execution: MergeExecution, iterations=()) -> bool:
        """Feedback at 10 Hz until the execution ends (a cancel becomes a coordinated stop); False on shutdown."""
        while self._now() < execution.end:
            if goal_handle.is_cancel_requested and not execution.cancel_requested:
                self._request_stop("cancelled by the operator")
                execution.cancel_requested = True
            feedback = self._feedback(execution)
            feedback.iterations = list(iterations)
            goal_handle.publish_feedback(feedback)
            if self._closing.wait(FEEDBACK_PERIOD):
                return False
        return True

    def _shutting_down(self, goal_handle, result: ExecuteMerge.Result) -> ExecuteMerge.Result:
        result.error_code = ExecuteMerge.Result.INVALID_GOAL
        result.error_string = "the planner is shutting down; the drivers finish the verified trajectories"
        goal_handle.abort()
        return result

    def _on_estimate(self, msg: PoseEstimate) -> None:
        self._estimate = msg

    def _fresh_estimate(self, since_ns: int, timeout: float) -> PoseEstimate | None:
        """The newest valid estimate whose every measurement was taken at or after since_ns, within timeout s; else
        the newest one heard (invalid, or older: its message says why), or None."""

        def fresh() -> bool:
            estimate = self._estimate
            return (
                estimate is not None
                and estimate.valid
                and estimate.oldest_measurement.sec * 1_000_000_000 + estimate.oldest_measurement.nanosec >= since_ns
            )

        self._wait(fresh, timeout)
        return self._estimate

    def _execute_measured(self, goal_handle, goal, result: ExecuteMerge.Result) -> ExecuteMerge.Result:
        """Measure and correct: the nominal move from where the axes are, then, while the part measured after
        settling is outside the tolerance, a correction move by what was measured (merging_core.measured_correction),
        at most max_corrections of them. Refused before anything moves without metrology, without a valid
        measured pose, or when a correction exceeds the cell's limit (a wrong measurement)."""
        metrology = self.model.metrology

        def refuse(code: int, message: str) -> ExecuteMerge.Result:
            result.error_code, result.error_string = code, message
            self.get_logger().warning(f"measured merge: {message}")
            goal_handle.abort()
            return result

        if metrology is None:
            return refuse(ExecuteMerge.Result.INVALID_GOAL, "the cell has no metrology section")
        tolerance = GoalTolerance.requested(
            goal.goal_position_tolerance or metrology.goal_position_tolerance,
            goal.goal_orientation_tolerance or metrology.goal_orientation_tolerance,
        )
        corrections = goal.max_corrections if goal.max_corrections >= 0 else metrology.max_corrections
        target = pose_from_msg(goal.request.target_pose, "target_pose")
        estimate = self._fresh_estimate(
            self.get_clock().now().nanoseconds - round(metrology.averaging_window * 1e9), ESTIMATE_WAIT
        )
        if estimate is None or not estimate.valid:
            why = "no estimate from the pose estimator" if estimate is None else estimate.message
            return refuse(ExecuteMerge.Result.INVALID_GOAL, f"measured merge refused, nothing moved: {why}")
        iterations = []
        # within the tolerance when the error plus the guard band is: sigma is per coordinate, the error a norm
        guard = metrology.guard_band_sigmas * math.sqrt(3.0)
        self._wait(lambda: all(state is not None for state in self._joint_states), CONNECT_WAIT)
        for iteration in range(corrections + 1):
            states = list(self._joint_states)
            if any(state is None for state in states):
                missing = [p.name for p, state in zip(self.model.positioners, states, strict=True) if state is None]
                return refuse(ExecuteMerge.Result.INVALID_JOINTS, f"no joint_states from the drivers of {missing}")
            kinematic, offset = axes_pose(self.model, [v for state in states for v in state.position[:3]])
            merge = copy.copy(goal.request)
            merge.execute, merge.use_measured_pose = True, False
            command, correction = target, 0.0
            if iteration > 0:
                command = commanded_target(kinematic, pose_from_msg(estimate.pose.pose, "measured pose"), target)
                correction, angle = kinematic.distance_to(command)
                if correction > metrology.correction_limit or angle > metrology.correction_angle_limit:
                    return refuse(
                        ExecuteMerge.Result.GOAL_TOLERANCE_VIOLATED,
                        f"correction {iteration} of {correction * 1e3:.4f} mm, {math.degrees(angle):.5f} deg exceeds "
                        f"the limit {metrology.correction_limit * 1e3:g} mm, "
                        f"{math.degrees(metrology.correction_angle_limit):g} deg: a wrong measurement? nothing moved",
                    )
                merge.docking, merge.duration = DockingApproach(), 0.0  # a straight, shortest correction move
            merge.target_pose = pose_to_msg(command)
            result.plan, execution = self._plan(merge, tolerance, start=(kinematic, offset))
            if execution is None:
                busy = result.plan.error_code == MergePlan.BUSY
                code = ExecuteMerge.Result.BUSY if busy else ExecuteMerge.Result.INVALID_GOAL
                return refuse(code, result.plan.message)
            if not self._follow(goal_handle, execution, iterations):
                return self._shutting_down(goal_handle, result)
            result.peak_internal_force = max(result.peak_internal_force, execution.peak_internal_force)
            if execution.path_stop is not None:
                stop = execution.path_stop
                result.error_code = ExecuteMerge.Result.STOPPED
                result.error_string = f"coordinated stop by {stop.origin}: {stop.reason}"
                goal_handle.canceled() if execution.cancel_requested else goal_handle.abort()
                return result
            settled_ns = self.get_clock().now().nanoseconds  # every averaged measurement taken since
            estimate = self._fresh_estimate(settled_ns, metrology.averaging_window + MEASUREMENT_WAIT)
            if estimate is None or not estimate.valid:
                why = "no estimate" if estimate is None else estimate.message
                return refuse(ExecuteMerge.Result.GOAL_TOLERANCE_VIOLATED, f"after move {iteration}: {why}")
            measured = pose_from_msg(estimate.pose.pose, "measured pose")
            position_error, orientation_error = measured.distance_to(target)
            record = AlignmentIteration(
                iteration=iteration,
                target=goal.request.target_pose,
                commanded_target=pose_to_msg(command),
                correction=correction,
                measured=estimate,
                position_error=position_error,
                orientation_error=orientation_error,
                within_tolerance=tolerance.holds(
                    position_error + guard * estimate.position_sigma, orientation_error + guard * estimate.angle_sigma
                ),
            )
            record.header.stamp = estimate.header.stamp
            self.iteration_publisher.publish(record)
            iterations.append(record)
            self.get_logger().info(
                f"measured merge, move {iteration}: {position_error * 1e3:.4f} mm, "
                f"{math.degrees(orientation_error):.5f} deg from the target (sigma {estimate.position_sigma * 1e6:.1f} um)"
            )
            if record.within_tolerance:
                break
        result.iterations = iterations
        result.final_pose = iterations[-1].measured.pose.pose
        result.position_error, result.orientation_error = (
            iterations[-1].position_error,
            iterations[-1].orientation_error,
        )
        moves = f"{len(iterations)} move(s) ({len(iterations) - 1} correction(s))"
        errors = f"{result.position_error * 1e3:.4f} mm, {math.degrees(result.orientation_error):.5f} deg measured"
        if iterations[-1].within_tolerance:
            result.error_code = ExecuteMerge.Result.SUCCESSFUL
            result.error_string = f"at the target within {tolerance.label()} after {moves}: {errors}"
            self._last_merge = (result.error_string, OK)
            goal_handle.succeed()
        else:
            result.error_code = ExecuteMerge.Result.GOAL_TOLERANCE_VIOLATED
            result.error_string = f"outside {tolerance.label()} after {moves}: {errors}"
            self._last_merge = (result.error_string, WARN)
            goal_handle.abort()
        return result

    def _request_stop(self, reason: str) -> None:
        """Ask the drivers for a coordinated stop; they design it within the e-stop limits and announce it."""
        msg = PathStop(origin=self.get_fully_qualified_name(), reason=reason)
        msg.header.stamp = self.get_clock().now().to_msg()
        self.stop_publisher.publish(msg)

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    @staticmethod
    def _measured(part_pose: PoseStamped | None) -> Pose | None:
        return None if part_pose is None else pose_from_msg(part_pose.pose, PART_POSE_TOPIC)

    def _feedback(self, execution: MergeExecution) -> ExecuteMerge.Feedback:
        feedback = ExecuteMerge.Feedback()
        feedback.header.stamp = self.get_clock().now().to_msg()
        part_pose = self._part_pose  # one message: the pose is compared with the plan at its own stamp
        measured_time = seconds(part_pose.header.stamp) if part_pose is not None else 0.0
        feedback.status = execution.status(self._now(), self._measured(part_pose), measured_time)
        feedback.status.header.stamp = feedback.header.stamp
        execution.joint_feedback(feedback, list(self._joint_states))
        return feedback

    def request_finish(self) -> None:
        self._closing.set()

    def finished(self) -> bool:
        with self._in_flight_lock:
            return self._in_flight == 0

    def destroy_node(self):
        self.listener.close()
        return super().destroy_node()


def check_stroke_with_offset(model, verified, offset) -> None:
    """OUT_OF_STROKE when the plan's axis travel, shifted by the axes' offset (12,) m, leaves a stroke."""
    low, high = model.axis_limit("stroke_min"), model.axis_limit("stroke_max")
    peaks = verified.report.peaks
    for values, bound, side, outside in (
        (peaks.min_position + offset, low, "below", np.less),
        (peaks.max_position + offset, high, "above", np.greater),
    ):
        beyond = outside(values, bound)
        if beyond.any():
            axis = int(np.argmax(beyond))
            raise PlanningError(
                ErrorCode.OUT_OF_STROKE,
                f"{model.joint_names[axis]} would reach {values[axis] * 1e3:.3f} mm (with its offset "
                f"{offset[axis] * 1e3:.3f} mm from the planning model), {side} its stroke limit {bound[axis] * 1e3:.3f} mm",
            )


def main(args=None):
    run_node(PlannerNode, args, lambda: DrainingMultiThreadedExecutor(num_threads=3))


if __name__ == "__main__":
    main()
