"""The operator side of the graph: a node in its own context and spin thread that waits for the system, calls
/plan_merge and watches the part. Used by merging-demo, merging-bringup and merging-request."""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.action import ActionClient
from rclpy.action.client import ClientGoalHandle
from rclpy.experimental import EventsExecutor
from rclpy.task import Future
from sensor_msgs.msg import JointState

from merging_core.pose import Pose
from merging_interfaces.action import ExecuteMerge
from merging_interfaces.msg import BallJointForces, MergePlan, PathStop
from merging_interfaces.srv import PlanMerge
from merging_ros.conversions import pose_from_msg, seconds
from merging_ros.node_runner import SPIN_TIMEOUT, poll_until
from merging_ros.topics import (
    BALL_JOINT_FORCES_TOPIC,
    CONTROLLER_STATE_TOPIC,
    EXECUTE_MERGE_ACTION,
    JOINT_STATES_TOPIC,
    JOINT_TRAJECTORY_TOPIC,
    PART_POSE_TOPIC,
    PATH_STOP_TOPIC,
    PLAN_EVENTS_TOPIC,
    PLAN_MERGE_SERVICE,
    SERVICE_QOS,
    positioner_topic,
)


class MergeClient:
    """An operator's client of the cell in namespace: plans, executions, and what the cell reports."""

    def __init__(self, name: str = "merging_operator", namespace: str = "/", positioners: Sequence[str] = ()):
        """positioners: those whose joint_states to follow (joint_state_stamps)."""
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, namespace=namespace, context=self.context)
        self.part_pose_msg: PoseStamped | None = None
        self.peak_internal_force = 0.0
        self.path_stop: PathStop | None = None
        self.feedback: ExecuteMerge.Feedback | None = None  # of the merge started last (start_merge)
        self.node.create_subscription(PathStop, PATH_STOP_TOPIC, self._on_path_stop, 10)
        self.node.create_subscription(PoseStamped, PART_POSE_TOPIC, self._on_pose, 10)
        self.node.create_subscription(BallJointForces, BALL_JOINT_FORCES_TOPIC, self._on_forces, 10)
        self.joint_state_stamps: dict[str, float] = {}  # positioner -> s of the common clock of its newest joint_states
        for positioner in positioners:
            self.node.create_subscription(
                JointState, positioner_topic(positioner, JOINT_STATES_TOPIC), self._joint_state_callback(positioner), 10
            )
        self.plan_client = self.node.create_client(PlanMerge, PLAN_MERGE_SERVICE, qos_profile=SERVICE_QOS)
        self.execute_client = ActionClient(self.node, ExecuteMerge, EXECUTE_MERGE_ACTION)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.closing = threading.Event()
        self.thread = threading.Thread(target=self._spin, name=f"{name}_spin")
        self.thread.start()

    def on_spin_thread(self, request: Callable[[], Future]) -> Future:
        """A future for the outcome of request(), an rclpy *_async call made on the spin thread. rclpy 7.1's
        ActionClient drops a response that arrives before the call has registered its request, leaving the
        future pending forever (ros2/rclpy#1123); on the thread that handles the responses it cannot race."""
        outcome = Future()
        self.executor.create_task(lambda: request().add_done_callback(lambda done: outcome.set_result(done.result())))
        return outcome

    def send_goal(self, goal: ExecuteMerge.Goal, feedback_callback=None) -> Future:
        """/execute_merge goal; the future's result is the ClientGoalHandle."""
        return self.on_spin_thread(lambda: self.execute_client.send_goal_async(goal, feedback_callback))

    def start_merge(self, goal: ExecuteMerge.Goal, timeout: float = 30.0) -> tuple[ClientGoalHandle, Future]:
        """Send one /execute_merge goal (the one way to execute a merge) and return its handle (to cancel) and the
        future of its result once accepted; self.feedback holds the newest feedback meanwhile."""
        self.feedback = None
        accepted = self.send_goal(goal, lambda msg: setattr(self, "feedback", msg.feedback))
        self.wait_until(accepted.done, timeout, f"acceptance of the {EXECUTE_MERGE_ACTION} goal")
        handle = accepted.result()
        if not handle.accepted:
            raise RuntimeError(f"the planner rejected the {EXECUTE_MERGE_ACTION} goal")
        return handle, self.on_spin_thread(handle.get_result_async)

    def _spin(self) -> None:
        while not self.closing.is_set() and self.context.ok():
            self.executor.spin_once(timeout_sec=SPIN_TIMEOUT)

    def _on_pose(self, msg: PoseStamped) -> None:
        self.part_pose_msg = msg

    @property
    def part_pose(self) -> Pose | None:
        """The newest measured part pose, m and unit quaternion in the cell frame; converted on demand."""
        msg = self.part_pose_msg
        return None if msg is None else pose_from_msg(msg.pose, PART_POSE_TOPIC)

    def _on_path_stop(self, msg: PathStop) -> None:
        if self.path_stop is None and msg.path_deceleration > 0.0:  # a request is not yet a stop
            self.path_stop = msg

    def _joint_state_callback(self, positioner: str):
        def on_joint_state(msg: JointState) -> None:
            self.joint_state_stamps[positioner] = seconds(msg.header.stamp)

        return on_joint_state

    def _on_forces(self, msg: BallJointForces) -> None:
        self.peak_internal_force = max(self.peak_internal_force, msg.peak_internal_force)

    def wait_for(self, future: Future, timeout: float, what: str):
        """future's result as soon as it is done: its done callback wakes the caller (no polling interval adds to a
        round trip: the benchmarks time round trips with it); TimeoutError naming what after timeout s. The demo and
        the tests keep wait_until's 50 ms polling: with this wait, 3 of 4 cia402 runs here saw a driver next to the
        simulated cell miss its heartbeat before the motion (EMCY 0x8130), 0 of 5 with polling; the cause
        is not found."""
        done = threading.Event()
        future.add_done_callback(lambda _: done.set())
        if not done.wait(timeout):
            raise TimeoutError(f"timed out after {timeout:.0f} s waiting for {what}")
        return future.result()

    def wait_until(self, predicate, timeout: float, what: str):
        if not poll_until(predicate, timeout, 0.05):
            raise TimeoutError(f"timed out after {timeout:.0f} s waiting for {what}")

    def recorded(self, topics: list[str]) -> bool:
        """True when the recorder subscribes to every one of topics (relative to the cell namespace)."""
        return all(
            any(info.node_name == "recorder" for info in self.node.get_subscriptions_info_by_topic(resolved))
            for resolved in (self.node.resolve_topic_name(topic) for topic in topics)
        )

    def drivers_connected(self, positioners: list[str]) -> bool:
        """True when an axis driver subscribes to each positioner's trajectory topic."""
        return all(
            any(
                info.node_name == "axis_driver"
                for info in self.node.get_subscriptions_info_by_topic(
                    self.node.resolve_topic_name(positioner_topic(name, JOINT_TRAJECTORY_TOPIC))
                )
            )
            for name in positioners
        )

    def wait_ready(self, positioners: list[str], timeout: float = 60.0, recording: bool = True) -> None:
        self.wait_until(lambda: self.plan_client.service_is_ready(), timeout, PLAN_MERGE_SERVICE)
        # the action's endpoints are discovered apart from the service's: a goal sent before is lost unanswered
        self.wait_until(lambda: self.execute_client.server_is_ready(), timeout, EXECUTE_MERGE_ACTION)
        self.wait_until(lambda: self.part_pose_msg is not None, timeout, PART_POSE_TOPIC)
        self.wait_until(lambda: self.drivers_connected(positioners), timeout, "the four axis drivers")
        if recording:
            topics = [PART_POSE_TOPIC, BALL_JOINT_FORCES_TOPIC, PLAN_EVENTS_TOPIC]
            for name in positioners:
                topics += [
                    positioner_topic(name, topic)
                    for topic in (
                        JOINT_STATES_TOPIC,
                        JOINT_TRAJECTORY_TOPIC,
                        CONTROLLER_STATE_TOPIC,
                    )
                ]
            self.wait_until(lambda: self.recorded(topics), timeout, "the recorder to subscribe to every topic")

    def plan_merge(self, request: PlanMerge.Request, timeout: float = 30.0) -> MergePlan:
        future = self.plan_client.call_async(request)
        self.wait_until(future.done, timeout, f"the {PLAN_MERGE_SERVICE} answer")
        return future.result().plan

    def now(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def close(self) -> None:
        """End the spin thread and destroy the node and its DDS participant (Node.destroy_node leaves the action
        client, which keeps the node and the participant alive with its endpoints while this process lives)."""
        self.closing.set()
        self.thread.join(10.0)
        self.executor.shutdown()
        self.execute_client.destroy()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        self.context.destroy()


def progress_line(elapsed: float, duration: float, pose: Pose, target: Pose, peak_internal: float) -> str:
    fraction = min(max(elapsed / duration, 0.0), 1.0)
    bar = "#" * int(30 * fraction) + "." * (30 - int(30 * fraction))
    position_error, angle_error = pose.distance_to(target)
    return (
        f"\r[{bar}] {fraction * 100:5.1f} %  t {max(elapsed, 0.0):6.2f}/{duration:.2f} s  "
        f"pose error {position_error * 1e3:8.4f} mm {np.degrees(angle_error):8.5f} deg  "
        f"peak internal force {peak_internal:7.1f} N"
    )
