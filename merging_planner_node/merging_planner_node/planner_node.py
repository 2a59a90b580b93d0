"""planner_node: offers /plan_merge, publishes the four positioner trajectories with one common start time."""

from __future__ import annotations

import contextlib
import threading
import time

from geometry_msgs.msg import PoseStamped
from rclpy.action import ActionServer, CancelResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from merging_core.errors import ErrorCode, PlanningError
from merging_core.goal_tolerance import GoalTolerance
from merging_core.planner import plan_merge
from merging_core.system_model import ConfigError, default_model_path, load_model
from merging_core.verification import POINT_PERIOD, check_stroke_with_offset
from merging_interfaces.action import ExecuteMerge
from merging_interfaces.msg import (
    BallJointForces,
    MergePlan,
    PathStop,
    PlanMergeEvent,
)
from merging_interfaces.srv import PlanMerge
from merging_ros.conversions import pose_from_msg, time_msg
from merging_ros.diagnostics import OK, DiagnosticsReporter
from merging_ros.listener import Listener
from merging_ros.node_runner import DrainingMultiThreadedExecutor, GracefulNode, poll_until, run_node
from merging_ros.parameters import NodeParameter, declare_parameters
from merging_ros.topics import (
    BALL_JOINT_FORCES_TOPIC,
    EXECUTE_MERGE_ACTION,
    JOINT_STATES_TOPIC,
    JOINT_TRAJECTORY_TOPIC,
    PART_POSE_TOPIC,
    PATH_STOP_TOPIC,
    PLAN_EVENTS_TOPIC,
    PLAN_MERGE_SERVICE,
    SERVICE_QOS,
    TRAJECTORY_QOS,
    positioner_topic,
)

from .execution_schedule import ExecutionSchedule
from .merge_action import MergeAction
from .merge_execution import MergeExecution
from .plan_messages import plan_to_msg, spec_from_request

DIAGNOSTICS_CHECK = 0.2  # s between looks at the planner's state (published at 1 Hz and on a change of level)
CONNECT_WAIT = 5.0  # s a request waits for the part pose and the drivers (discovery after a start takes seconds)
POLL_INTERVAL = 0.01  # s; the subscriptions' callbacks run on the listener's thread
RESULT_KEPT = 60.0  # s a finished goal's result stays fetchable (rclpy keeps each plan 900 s by default)
EVENT_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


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
        self.part_pose: PoseStamped | None = None  # the newest /part/pose, replaced whole: pose and stamp agree
        self.schedule = ExecutionSchedule()  # one merge at a time
        # Shutdown: long-running callbacks end early; run_node spins until no callback is in flight.
        self.closing = threading.Event()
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
        self.joint_states = [None] * len(self.model.positioners)  # each driver's newest JointState
        for index, positioner in enumerate(self.model.positioners):
            topic = positioner_topic(positioner.name, JOINT_STATES_TOPIC)
            self.listener.subscribe(JointState, topic, self._joint_state_callback(index), 10)
        self.action = MergeAction(self, EVENT_QOS)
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
        self.last_merge = ("", OK)  # the newest execution's outcome and its level
        self.create_timer(DIAGNOSTICS_CHECK, self._report_diagnostics)
        self.get_logger().info(f"ready: {PLAN_MERGE_SERVICE} for {len(self.model.positioners)} positioners")

    def _report_diagnostics(self) -> None:
        """WARN after a merge that did not end at its target (until the next one does), else OK."""
        outcome, level = self.last_merge
        executing = self.schedule.running(self.now())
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
        self.part_pose = msg

    def _on_plan_merge(self, request: PlanMerge.Request, response: PlanMerge.Response) -> PlanMerge.Response:
        with self._callback_in_flight():
            response.plan, _ = self.plan(request.request, GoalTolerance())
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

    def wait(self, condition, timeout: float):
        """poll_until that gives up as soon as the node is shutting down."""
        return poll_until(lambda: condition() or self.closing.is_set(), timeout, POLL_INTERVAL) and condition()

    def plan(self, merge, tolerance: GoalTolerance, start=None) -> tuple[MergePlan, MergeExecution | None]:
        """Plan one request, and with merge.execute start executing it (the one execution path of /plan_merge and
        /execute_merge); every call is also published as a PlanMergeEvent. start: (pose, axis offset) to plan from
        instead of the request's (a measured merge plans from where the axes are, merging_core.measured_correction)."""
        started = time.perf_counter()
        execution = None
        reserved = False
        try:
            if merge.execute:
                self.schedule.reserve(self.now())
                reserved = True
            offset = None
            if start is not None:
                initial, offset = start
            elif merge.use_measured_pose:
                self.wait(lambda: self.part_pose is not None, CONNECT_WAIT)
                measured = self.part_pose
                if measured is None:
                    raise PlanningError(
                        ErrorCode.NO_MEASURED_POSE,
                        f"use_measured_pose is set but no /part/pose received within {CONNECT_WAIT:.0f} s",
                    )
                initial = pose_from_msg(measured.pose, "measured part pose")
            else:
                initial = pose_from_msg(merge.initial_pose, "initial_pose")
            if merge.execute:
                self.wait(lambda: not self._unconnected_drivers(), CONNECT_WAIT)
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
                self.schedule.release(execution)
                reserved = False
        except PlanningError as error:
            plan = MergePlan(success=False, error_code=int(error.code), message=error.message)
        except ConfigError as error:
            plan = MergePlan(success=False, error_code=MergePlan.INTERNAL_ERROR, message=str(error))
        finally:
            if reserved:
                self.schedule.release(None)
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
        execution = self.schedule.execution
        if execution is not None:
            execution.on_internal_force(msg.peak_internal_force)

    def _joint_state_callback(self, index: int):
        def store(msg: JointState) -> None:
            self.joint_states[index] = msg

        return store

    def _on_path_stop(self, msg: PathStop) -> None:
        execution = self.schedule.execution
        if msg.path_deceleration > 0.0 and execution is not None:  # a request carries no ramp: not yet a stop
            execution.on_path_stop(msg)

    def _execute(self, goal_handle) -> ExecuteMerge.Result:
        with self._callback_in_flight():
            return self.action.execute(goal_handle)

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def request_finish(self) -> None:
        self.closing.set()

    def finished(self) -> bool:
        with self._in_flight_lock:
            return self._in_flight == 0

    def destroy_node(self):
        self.listener.close()
        return super().destroy_node()


def main(args=None):
    run_node(PlannerNode, args, lambda: DrainingMultiThreadedExecutor(num_threads=3))


if __name__ == "__main__":
    main()
