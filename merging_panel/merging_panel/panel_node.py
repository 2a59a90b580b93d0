"""merging-panel: the operator panel, a web server node (rclpy and aiohttp in one process, the server on its own
thread). It watches the cell (drivers, axes, part, forces, stops, diagnostics), previews plans through /plan_merge,
executes the previewed one through /execute_merge, stops whatever moves (a coordinated stop), and records every
command it is sent on operator/commands with its origin. Bound to 127.0.0.1:8080 unless --host / --port say
otherwise; with --token-file, Execute and Stop need the operator token."""

from __future__ import annotations

import argparse
import asyncio
import math
import sys
import threading
import uuid
from collections import OrderedDict
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from rclpy.action import ActionClient
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rclpy.serialization import deserialize_message
from rclpy.task import Future
from sensor_msgs.msg import JointState

from merging_core.human_pose import pose_text
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_interfaces.action import ExecuteMerge
from merging_interfaces.msg import BallJointForces, DriverStatus, MergeRequest, MergeStatus, OperatorCommand, PathStop
from merging_interfaces.srv import PlanMerge
from merging_ros.conversions import pose_from_msg, pose_to_msg
from merging_ros.node_runner import run_node
from merging_ros.topics import (
    BALL_JOINT_FORCES_TOPIC,
    DIAGNOSTICS_TOPIC,
    DRIVER_STATUS_TOPIC,
    EXECUTE_MERGE_ACTION,
    JOINT_STATES_TOPIC,
    OPERATOR_COMMANDS_QOS,
    OPERATOR_COMMANDS_TOPIC,
    PART_POSE_TOPIC,
    PATH_STOP_TOPIC,
    PLAN_MERGE_SERVICE,
    SERVICE_QOS,
    positioner_topic,
)

from . import DEFAULT_PORT
from .access import Access
from .cell_drawing import cell_drawing
from .plan_form import MergeForm
from .plan_summary import plan_summary
from .web_server import WebServer

PREVIEWS_KEPT = 20  # previewed requests an Execute may name
STATE_NAMES = {value: name for name, value in vars(DriverStatus).items() if name.isupper() and isinstance(value, int)}
PHASE_NAMES = {value: name for name, value in vars(MergeStatus).items() if name.isupper() and isinstance(value, int)}
RESULT_NAMES = {
    value: name for name, value in vars(ExecuteMerge.Result).items() if name.isupper() and isinstance(value, int)
}
MOVING_STATES = (DriverStatus.FOLLOWING, DriverStatus.STOPPING)


class PanelNode(Node):
    """The panel's side of the graph; every public method may be called from the web server's thread."""

    def __init__(self, options: argparse.Namespace):
        super().__init__("merging_panel")
        self.model = load_model(options.config)
        self.access = Access.from_file(options.token_file)
        self.bag_root = Path(options.bags).resolve()
        self.lock = threading.Lock()
        self.backends: dict[str, str] = {}
        self.forces: BallJointForces | None = None
        self.peak_internal_force = 0.0  # N, since the panel's newest Execute
        self.stop: PathStop | None = None  # the newest coordinated stop, until the next Execute
        self.previews: OrderedDict[str, MergeRequest] = OrderedDict()
        self.target = Pose(self.model.nominal_position, self.model.nominal_rotation)
        self.merge: dict = {"active": False}
        self.goal_handle = None
        names = [p.name for p in self.model.positioners]
        # The fast streams are taken as raw bytes and only the newest is decoded, when the page asks (a decoded
        # subscription to each of the 500 messages/s cost the live view ~5 % of a core)
        self.raw: dict[str, bytes] = {}
        self.raw_types: dict[str, type] = {}
        for name in names:
            for kind, topic in ((DriverStatus, DRIVER_STATUS_TOPIC), (JointState, JOINT_STATES_TOPIC)):
                self._subscribe_raw(kind, positioner_topic(name, topic))
        self._subscribe_raw(PoseStamped, PART_POSE_TOPIC)
        self.create_subscription(BallJointForces, BALL_JOINT_FORCES_TOPIC, self._on_forces, qos_profile_sensor_data)
        self.create_subscription(PathStop, PATH_STOP_TOPIC, self._on_path_stop, 10)
        self.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self._on_diagnostics, 10)
        self.plan_client = self.create_client(PlanMerge, PLAN_MERGE_SERVICE, qos_profile=SERVICE_QOS)
        self.execute_client = ActionClient(self, ExecuteMerge, EXECUTE_MERGE_ACTION)
        self.commands = self.create_publisher(OperatorCommand, OPERATOR_COMMANDS_TOPIC, OPERATOR_COMMANDS_QOS)
        self.stop_publisher = self.create_publisher(PathStop, PATH_STOP_TOPIC, 10)
        self.web = WebServer(self, options.host, options.port)
        self.web.start()
        self.get_logger().info(
            f"operator panel on {self.web.address}" + (" (token required)" * bool(self.access.token))
        )

    # -- what the cell reports (executor thread)

    def _subscribe_raw(self, kind, topic: str) -> None:
        def store(data: bytes) -> None:
            self.raw[topic] = data

        self.create_subscription(kind, topic, store, qos_profile_sensor_data, raw=True)
        self.raw_types[topic] = kind

    def _newest(self, topic: str):
        """The newest message on topic, decoded, or None."""
        data = self.raw.get(topic)
        return None if data is None else deserialize_message(data, self.raw_types[topic])

    def _on_forces(self, msg: BallJointForces) -> None:
        self.forces = msg
        self.peak_internal_force = max(self.peak_internal_force, msg.peak_internal_force)

    def _on_path_stop(self, msg: PathStop) -> None:
        if msg.path_deceleration > 0.0 and self.stop is None:  # the first, until the next Execute
            with self.lock:
                self.stop = msg

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            backend = next((kv.value for kv in status.values if kv.key == "backend"), None)
            if backend is not None:
                self.backends[status.name] = backend

    # -- the live view

    def snapshot(self, presented_token: str | None) -> dict:
        """The cell now, JSON-ready (SI, plus mm and deg where labelled)."""
        now = self.get_clock().now().nanoseconds
        timeout = self.model.supervision.heartbeat_timeout
        f_max = self.model.axis_limit("f_max")
        axis_force = None if self.forces is None else np.asarray(self.forces.axis_force, dtype=float)
        positioners = []
        drivers = {}
        axis_positions = []
        for index, positioner in enumerate(self.model.positioners):
            status = drivers[positioner.name] = self._newest(positioner_topic(positioner.name, DRIVER_STATUS_TOPIC))
            joints = self._newest(positioner_topic(positioner.name, JOINT_STATES_TOPIC))
            positions = None if joints is None else np.asarray(joints.position, dtype=float)
            axis_positions.append(positions)
            low, high = positioner.stroke
            axes = []
            for k, joint in enumerate(positioner.joint_names):
                column = 3 * index + k
                axes.append(
                    {
                        "joint": joint,
                        "position_mm": None if positions is None else positions[k] * 1e3,
                        "stroke_mm": [low[k] * 1e3, high[k] * 1e3],
                        "force_n": None if axis_force is None else axis_force[column],
                        "force_limit_n": f_max[column],
                    }
                )
            entry = {"name": positioner.name, "axes": axes, "state": "NO DRIVER", "message": "", "margin_ms": None}
            if status is not None:
                entry.update(
                    state=STATE_NAMES.get(status.state, str(status.state)),
                    message=status.message,
                    margin_ms=(timeout - status.longest_silence) * 1e3,
                    age_ms=(now - (status.header.stamp.sec * 1_000_000_000 + status.header.stamp.nanosec)) * 1e-6,
                )
            positioners.append(entry)
        pose_msg = self._newest(PART_POSE_TOPIC)
        part = None
        if pose_msg is not None:
            pose = pose_from_msg(pose_msg.pose, PART_POSE_TOPIC)
            error, angle = pose.distance_to(self.target)
            part = {"pose": pose_text(pose), "error_mm": error * 1e3, "error_deg": math.degrees(angle)}
        with self.lock:
            stop = self.stop
            merge = dict(self.merge)
        ball_joint_forces = None
        if self.forces is not None:
            ball_joint_forces = np.array([[f.x, f.y, f.z] for f in self.forces.force], dtype=float)
        return {
            "positioners": positioners,
            "drawing": cell_drawing(self.model, axis_positions, ball_joint_forces, axis_force),
            "part": part,
            "target": pose_text(self.target),
            "internal_force_n": None if self.forces is None else self.forces.peak_internal_force,
            "peak_internal_force_n": self.peak_internal_force,
            "internal_force_alarm_n": self.model.supervision.internal_force_alarm,
            "stop": None if stop is None else {"origin": stop.origin, "reason": stop.reason},
            "moving": any(status is not None and status.state in MOVING_STATES for status in drivers.values())
            or merge["active"],
            "merge": merge,
            "backend": ", ".join(sorted(set(self.backends.values()))) or "unknown",
            "role": self.access.role(presented_token),
            "token_required": self.access.token is not None,
        }

    # -- commands (web server thread)

    def record(self, origin: str, command: str, detail: str, accepted: bool, outcome: str) -> None:
        msg = OperatorCommand(origin=origin, command=command, detail=detail, accepted=accepted, outcome=outcome)
        msg.header.stamp = self.get_clock().now().to_msg()
        self.commands.publish(msg)

    async def preview(self, form: MergeForm, origin: str) -> dict:
        """/plan_merge without execute for form; the plan's summary, with a preview id for Execute."""
        request = PlanMerge.Request(request=merge_request(form))
        if not self.plan_client.service_is_ready():
            outcome = f"{PLAN_MERGE_SERVICE} is not available"
            self.record(origin, OperatorCommand.PREVIEW, form.describe(), False, outcome)
            return {"success": False, "error_code": "UNAVAILABLE", "message": outcome, "field": "form"}
        answer = await self._await(lambda: self.plan_client.call_async(request))
        summary = plan_summary(answer.plan)
        if answer.plan.success:
            preview_id = uuid.uuid4().hex
            with self.lock:
                self.previews[preview_id] = request.request
                while len(self.previews) > PREVIEWS_KEPT:
                    self.previews.popitem(last=False)
            summary.update(preview_id=preview_id, target=pose_text(form.target), detail=form.describe())
        outcome = answer.plan.message if answer.plan.success else f"{summary['error_code']}: {answer.plan.message}"
        self.record(origin, OperatorCommand.PREVIEW, form.describe(), True, outcome)
        return summary

    async def execute(self, preview_id: str, origin: str, token: str | None) -> tuple[int, dict]:
        """The previewed request through /execute_merge: (HTTP status, answer). Progress follows in snapshot()."""
        with self.lock:
            request = self.previews.get(preview_id)
        detail = f"preview {preview_id}"
        if not self.access.may_command(token):
            self.record(origin, OperatorCommand.EXECUTE, detail, False, "refused: no operator token")
            return 403, {"message": "Execute needs the operator token (this panel is read-only without it)"}
        if request is None:
            self.record(origin, OperatorCommand.EXECUTE, detail, False, "refused: unknown preview")
            return 404, {"message": f"no preview {preview_id!r}: preview the plan first"}
        if not self.execute_client.server_is_ready():
            self.record(origin, OperatorCommand.EXECUTE, detail, False, f"{EXECUTE_MERGE_ACTION} unavailable")
            return 503, {"message": f"{EXECUTE_MERGE_ACTION} is not available"}
        target = pose_from_msg(request.target_pose, "target")
        with self.lock:
            self.target, self.stop, self.peak_internal_force = target, None, 0.0
            self.merge = {"active": True, "phase": "SENT", "progress": 0.0, "message": "goal sent"}
        handle = await self._await(
            lambda: self.execute_client.send_goal_async(ExecuteMerge.Goal(request=request), self._on_feedback)
        )
        if not handle.accepted:
            with self.lock:
                self.merge = {"active": False, "phase": "REJECTED", "message": "the planner rejected the goal"}
            self.record(origin, OperatorCommand.EXECUTE, detail, True, "goal rejected by the planner")
            return 409, {"message": "the planner rejected the goal"}
        self.goal_handle = handle
        self.record(origin, OperatorCommand.EXECUTE, detail, True, f"goal accepted: target {pose_text(target)}")
        handle.get_result_async().add_done_callback(self._on_result)
        return 200, {"message": "executing"}

    def stop_motion(self, origin: str) -> tuple[int, dict]:
        """A coordinated stop of whatever moves, for anyone who sees the page (only motion needs the operator token):
        a stop request to the drivers, and the panel's goal cancelled; recorded with its origin and role."""
        request = PathStop(origin=self.get_fully_qualified_name(), reason=f"operator stop from the panel ({origin})")
        request.header.stamp = self.get_clock().now().to_msg()
        self.stop_publisher.publish(request)
        handle = self.goal_handle
        if handle is not None:
            self.executor.create_task(handle.cancel_goal_async)
        self.record(origin, OperatorCommand.STOP, "", True, "stop requested from the drivers")
        return 200, {"message": "stop requested"}

    def _on_feedback(self, msg) -> None:
        status = msg.feedback.status
        with self.lock:
            self.merge.update(
                phase=PHASE_NAMES.get(status.phase, str(status.phase)),
                progress=status.progress,
                duration=status.duration,
                message=status.message,
            )

    def _on_result(self, future: Future) -> None:
        result = future.result().result
        with self.lock:
            self.merge = {
                "active": False,
                "phase": RESULT_NAMES.get(result.error_code, str(result.error_code)),
                "progress": 1.0 if result.error_code == ExecuteMerge.Result.SUCCESSFUL else self.merge.get("progress"),
                "message": result.error_string,
                "position_error_mm": result.position_error * 1e3,
                "orientation_error_deg": math.degrees(result.orientation_error),
                "peak_internal_force_n": result.peak_internal_force,
            }
        self.goal_handle = None

    async def _await(self, request):
        """The result of request(), an rclpy *_async call, made on the executor's thread (rclpy 7.1's clients drop a
        response that arrives before the call registered its request: ros2/rclpy#1123), awaited on the caller's
        asyncio loop."""
        loop = asyncio.get_running_loop()
        outcome = loop.create_future()

        def deliver(done: Future) -> None:
            loop.call_soon_threadsafe(outcome.set_result, done.result())

        self.executor.create_task(lambda: request().add_done_callback(deliver))
        return await outcome

    def history(self) -> list[dict]:
        """The recorded bags under the bag root, newest first, with whether a report was written."""
        bags = sorted((p for p in self.bag_root.glob("*") if (p / "metadata.yaml").exists()), reverse=True)
        return [{"name": p.name, "report": (p / "report.md").exists()} for p in bags]

    def destroy_node(self) -> None:
        self.web.stop()
        super().destroy_node()


def merge_request(form: MergeForm) -> MergeRequest:
    """The MergeRequest (SI) of a form; never executed by PlanMerge (Execute goes through /execute_merge)."""
    request = MergeRequest(use_measured_pose=form.initial is None, profile=form.profile, duration=form.duration)
    if form.initial is not None:
        request.initial_pose = pose_to_msg(form.initial)
    request.target_pose = pose_to_msg(form.target)
    request.docking.standoff_distance = form.standoff
    request.docking.axis.x, request.docking.axis.y, request.docking.axis.z = (float(v) for v in form.docking_axis)
    request.docking.creep_speed = form.creep_speed
    return request


def parse_options(argv: list[str]) -> tuple[argparse.Namespace, list[str]]:
    parser = argparse.ArgumentParser(prog="merging-panel", description=__doc__)
    parser.add_argument("--host", default="127.0.0.1", help="address to serve on (default 127.0.0.1: this host only)")
    parser.add_argument("--port", type=int, default=DEFAULT_PORT, help=f"TCP port (default {DEFAULT_PORT})")
    parser.add_argument("--token-file", type=Path, help="file whose first line is the operator token")
    parser.add_argument("--bags", default="bags", help="folder of the recorded bags (History)")
    parser.add_argument("--config", default=str(default_model_path()), help="the cell's system YAML")
    return parser.parse_known_args(argv)


def main(argv: list[str] | None = None) -> None:
    options, ros_arguments = parse_options(sys.argv[1:] if argv is None else argv)
    run_node(lambda: PanelNode(options), args=[sys.argv[0], *ros_arguments])


if __name__ == "__main__":
    main()
