"""axis_driver_node: one positioner's driver, the bridge between ROS and its drives. It accepts
/positioner_<i>/joint_trajectory with joint_trajectory_controller semantics, forwards it to the drives, grants them
movement authority over it every loop step (merging_core.movement_authority), supervises what they report and the
peer drivers, and publishes joint_states, controller_state and its status. The drives execute; the driver never
moves an axis by itself, so a stall of this process shorter than the heartbeat timeout changes nothing in the motion.
Backends: sim, the simulated drives over ROS topics (drive/trajectory, drive/command, drive/state); cia402, CiA 402
drives over CANopen (merging_axis_driver.cia402_master), with drive/command still published as its heartbeat."""

from __future__ import annotations

import collections
import math
import threading
import time

import numpy as np
from rclpy.node import Node
from rclpy.time import Time
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory as JointTrajectoryMsg

from merging_core.joint_trajectory import AxisState, RejectedTrajectoryError
from merging_core.movement_authority import AUTHORITY_MARGIN, SAME_TRAJECTORY, AuthorityGrant, authority_start_ns
from merging_core.path_stop import (
    STOP_GRID_NS,
    STOP_LEAD,
    STOP_TIGHTENING,
    StopCommand,
    StoppingClock,
    StopRamp,
    design_stop,
    ramp_start_ns,
    trajectory_sampler,
)
from merging_core.system_model import default_model_path, load_model
from merging_core.watchdog_clock import WatchdogClock
from merging_interfaces.msg import DriveCommand, DriverStatus, JointTrajectoryControllerState
from merging_interfaces.msg import PathStop as PathStopMsg
from merging_ros.conversions import clock_epoch_ns, seconds, time_msg
from merging_ros.diagnostics import ERROR, OK, WARN, DiagnosticsReporter
from merging_ros.node_runner import PeriodicLoop, run_node
from merging_ros.parameters import NodeParameter, declare_parameters
from merging_ros.topics import (
    CONTROLLER_STATE_TOPIC,
    DIAGNOSTICS_TOPIC,
    DRIVE_COMMAND_TOPIC,
    DRIVE_STATE_TOPIC,
    DRIVE_TRAJECTORY_TOPIC,
    DRIVER_STATUS_TOPIC,
    JOINT_STATES_TOPIC,
    JOINT_TRAJECTORY_TOPIC,
    PATH_STOP_TOPIC,
    STATE_QOS,
    TRAJECTORY_QOS,
    TRAJECTORY_WATCH_QOS,
    cell_name,
    positioner_topic,
)
from merging_ros.trajectory_messages import accept_message, authority_grant, drive_command, stop_command

from .cia402_master import Cia402Error, Cia402Master, DriveReport
from .supervision import SupervisionLimits, detect_fault, silent_signals

DRIVE_FEED = "drive feed"  # the watched signal of this driver's own drives
CONNECTION_CHECK = 0.1  # s between looks, at start-up, for the drives' node on the command topics
BACKENDS = ("sim", "cia402")
REACHABLE = 0.1  # s: cia402 drives whose reports are older than this cannot be told to stop
STATE_NAMES = {
    DriverStatus.IDLE: "IDLE",
    DriverStatus.FOLLOWING: "FOLLOWING",
    DriverStatus.STOPPING: "STOPPING",
    DriverStatus.HOLDING: "HOLDING",
}
DEADLINE_GRACE = 2  # loop periods a driver just out of a stall waits for a peer's queued commands
# s before a trajectory's start by which every driver grants authority over it: a peer's command stamped later that
# grants none means it is not ready (the stop then begins about at the start, AUTHORITY_MARGIN after the verdict)
ARMING_DEADLINE = 0.3
EARLY_STOPS_KEPT = 8  # stops heard before this driver accepted its trajectory, kept for it

PARAMETERS = (
    NodeParameter("positioner", "positioner_1", "the positioner this driver drives (its namespace is <cell>/<it>)"),
    NodeParameter("system_file", str(default_model_path()), "the cell's system YAML (limits, supervision)"),
    NodeParameter("loop_rate", 50.0, "Hz of the supervision loop and of the movement-authority grants"),
    NodeParameter("realtime_priority", 0, "SCHED_FIFO priority of the loop, 0 = normal scheduling"),
    NodeParameter("backend", "sim", "how the drives are reached: sim (ROS topics) or cia402 (CANopen)"),
    NodeParameter("can_interface", "", "cia402: the python-can interface ('' = the system file's, e.g. socketcan)"),
    NodeParameter("can_channel", "", "cia402: this positioner's CAN channel ('' = the system file's, e.g. can0)"),
)


class AxisDriverNode(Node):
    def __init__(self):
        super().__init__("axis_driver")
        parameters = declare_parameters(self, PARAMETERS)
        self.positioner = parameters.positioner
        self.epoch_ns = clock_epoch_ns(self.get_clock().now().nanoseconds)
        model = load_model(parameters.system_file)
        names = [p.name for p in model.positioners]
        index = names.index(self.positioner)
        axes = model.positioners[index].axes
        self.stroke = model.positioners[index].stroke
        self.joint_names = model.positioners[index].joint_names
        self.period = 1.0 / float(parameters.loop_rate)
        # e-stop limits of all 12 axes, in model.joint_names order: a coordinated stop keeps every axis within them
        self.a_stop, self.j_stop = model.axis_limit("a_stop"), model.axis_limit("j_stop")
        self.positioner_names = names
        self.limits = SupervisionLimits.of(model.supervision, np.array([a.f_max for a in axes]))
        self.authority_lead = model.supervision.authority_lead
        self.trajectory = None
        self.peer_trajectories = {}  # positioner -> its accepted JointTrajectory, for designing stops of all 12 axes
        self.clock = StoppingClock()
        self.authority = None  # (ramp start ns, StopRamp): the newest authority designed
        self.heard_stops = collections.deque()  # StopCommands heard, not yet adopted (executor thread appends)
        # stops heard while this driver held no trajectory: a stop of the next one, announced while its drives loaded
        self.early_stops = collections.deque(maxlen=EARLY_STOPS_KEPT)
        self.armed = False  # whether the drives and every peer took authority over the trajectory before its start
        self.drive_state = None  # the drives' newest report (JointTrajectoryControllerState), replaced whole
        self.peer_commands = {}  # positioner -> (stamp s, its newest DriveCommand)
        self.speed_scaling = 1.0  # the trajectory clock's rate at the last control step
        self.watchdog_clock = WatchdogClock(self.period)
        self.longest_silence = 0.0
        self.sequence = 0
        self.command_sequence = 0
        self.status = (DriverStatus.IDLE, "no trajectory")
        self.lock = threading.Lock()  # a new trajectory replaces the old one between two control steps
        self.joint_state_publisher = self.create_publisher(JointState, JOINT_STATES_TOPIC, STATE_QOS)
        self.controller_state_publisher = self.create_publisher(
            JointTrajectoryControllerState, CONTROLLER_STATE_TOPIC, STATE_QOS
        )
        self.status_publisher = self.create_publisher(DriverStatus, DRIVER_STATUS_TOPIC, STATE_QOS)
        self.drive_trajectory_publisher = self.create_publisher(
            JointTrajectoryMsg, DRIVE_TRAJECTORY_TOPIC, TRAJECTORY_QOS
        )
        self.drive_command_publisher = self.create_publisher(DriveCommand, DRIVE_COMMAND_TOPIC, STATE_QOS)
        path_stop_topic = cell_name(self.get_namespace(), PATH_STOP_TOPIC)
        self.stop_publisher = self.create_publisher(PathStopMsg, path_stop_topic, STATE_QOS)
        # The trajectory topic is subscribed once the drives are connected: the planner (and clients) see a driver
        # as available only then, so no trajectory is published that its drives could miss.
        self.trajectory_subscription = None
        self.connection_timer = self.create_timer(CONNECTION_CHECK, self._connect_when_drives_listen)
        if parameters.backend not in BACKENDS:
            raise ValueError(f"backend {parameters.backend!r}: expected one of {list(BACKENDS)}")
        self.master = None
        if parameters.backend == "cia402":
            self._start_master(model, index, parameters)
        else:
            self.create_subscription(JointTrajectoryControllerState, DRIVE_STATE_TOPIC, self._on_drive_state, STATE_QOS)
        self.create_subscription(PathStopMsg, path_stop_topic, self._on_path_stop, 10)
        for peer, positioner in zip(names, model.positioners, strict=True):
            if peer != self.positioner:
                self.create_subscription(
                    DriveCommand,
                    cell_name(self.get_namespace(), positioner_topic(peer, DRIVE_COMMAND_TOPIC)),
                    self._peer_command_callback(peer),
                    STATE_QOS,
                )
                self.create_subscription(
                    JointTrajectoryMsg,
                    cell_name(self.get_namespace(), positioner_topic(peer, JOINT_TRAJECTORY_TOPIC)),
                    self._peer_trajectory_callback(positioner),
                    TRAJECTORY_WATCH_QOS,
                )
        self.backend = parameters.backend
        diagnostics_topic = cell_name(self.get_namespace(), DIAGNOSTICS_TOPIC)
        self.diagnostics = DiagnosticsReporter(self, self.positioner, diagnostics_topic)
        self.loop = PeriodicLoop(self, self.period, self._control_step, int(parameters.realtime_priority))
        self.loop.start()
        self.get_logger().info(f"ready: {self.positioner} at {1.0 / self.period:.0f} Hz")

    def _start_master(self, model, index: int, parameters) -> None:
        """cia402: join this positioner's bus and bring its drives up in the background."""
        config = model.canopen
        self.master = Cia402Master(
            model.positioners[index],
            config.node_ids[index],
            config,
            self.limits.heartbeat_timeout,
            self.limits.path_tolerance,
            lambda: self.get_clock().now().nanoseconds,
        )
        self.master.connect(
            parameters.can_interface or config.interface, parameters.can_channel or config.channels[index]
        )
        self.closing = threading.Event()
        threading.Thread(target=self._bring_up, daemon=True).start()

    def _bring_up(self) -> None:
        try:
            self.master.bring_up(self.epoch_ns, self.closing)
        except Cia402Error as error:
            self.get_logger().error(f"drives not brought up: {error}")
            self.status = (DriverStatus.IDLE, f"drives not brought up: {error}")
            return
        self.get_logger().info(f"drives {[node.id for node in self.master.nodes]} operation enabled")

    def _drives_listen(self) -> bool:
        """True once the drives report and the node that reports for them subscribes to this driver's
        drive/trajectory and drive/command (discovery here takes seconds, and may complete topic by topic); cia402:
        once they are enabled and answer SYNC."""
        if self.drive_state is None:
            return False
        if self.master is not None:
            return self.master.ready
        drives = {
            (i.node_name, i.node_namespace)
            for i in self.get_publishers_info_by_topic(self.resolve_topic_name(DRIVE_STATE_TOPIC))
        }
        return all(
            drives
            & {
                (i.node_name, i.node_namespace)
                for i in self.get_subscriptions_info_by_topic(self.resolve_topic_name(topic))
            }
            for topic in (DRIVE_TRAJECTORY_TOPIC, DRIVE_COMMAND_TOPIC)
        )

    def _connect_when_drives_listen(self) -> None:
        if self.trajectory_subscription is None and self._drives_listen():
            self.trajectory_subscription = self.create_subscription(
                JointTrajectoryMsg, JOINT_TRAJECTORY_TOPIC, self._on_trajectory, 10
            )
            self.connection_timer.cancel()
            self.get_logger().info("drives connected: accepting trajectories")

    def _now(self) -> float:
        return (self.get_clock().now().nanoseconds - self.epoch_ns) * 1e-9

    def _measured(self) -> AxisState:
        """The drives' newest actual state (at rest before their first report: the drives hold)."""
        state = self.drive_state
        position = np.zeros(3) if state is None else np.asarray(state.feedback.positions, dtype=float)
        return AxisState(position, np.zeros(3), np.zeros(3))

    def _on_drive_state(self, msg: JointTrajectoryControllerState) -> None:
        """Bridge the drives' report to the public topics, stamped when the drives sampled it."""
        self.drive_state = msg
        feedback = msg.feedback
        state = JointState(name=self.joint_names, position=feedback.positions, velocity=feedback.velocities)
        state.effort = feedback.effort
        state.header.stamp = msg.header.stamp
        self.joint_state_publisher.publish(state)
        msg.speed_scaling_factor = self.speed_scaling
        self.controller_state_publisher.publish(msg)

    def _on_drive_report(self, report: DriveReport) -> None:
        """cia402: the drives' answers to a SYNC as the drives' report (what drive/state carries with the sim)."""
        state = JointTrajectoryControllerState(joint_names=self.joint_names, speed_scaling_factor=1.0)
        state.header.stamp = time_msg(report.stamp_ns)
        demand = (report.demand, report.demand_velocity, report.demand_acceleration)
        for point in (state.reference, state.output):
            point.positions, point.velocities, point.accelerations = (x.tolist() for x in demand)
        feedback = state.feedback
        feedback.positions, feedback.velocities = report.actual.tolist(), report.velocity.tolist()
        feedback.effort = report.force.tolist()
        state.error.positions = (report.demand - report.actual).tolist()
        state.error.velocities = (report.demand_velocity - report.velocity).tolist()
        self._on_drive_state(state)

    def _peer_command_callback(self, peer: str):
        def on_peer_command(msg: DriveCommand) -> None:
            self.peer_commands[peer] = (seconds(msg.header.stamp, self.epoch_ns), msg)  # read only when it falls silent

        return on_peer_command

    def _on_path_stop(self, msg: PathStopMsg) -> None:
        self.heard_stops.append(stop_command(msg, self.epoch_ns))

    def _accept(self, msg: JointTrajectoryMsg, joint_names: list[str], stroke, state: AxisState):
        # A trajectory stamped 0 ("start now") starts AUTHORITY_MARGIN after receipt: the time its drives need to
        # buffer it and hear their first authority.
        return accept_message(msg, joint_names, stroke, self._now() + AUTHORITY_MARGIN, state, self.epoch_ns)

    def _peer_trajectory_callback(self, positioner):
        peer, joints, stroke = positioner.name, positioner.joint_names, positioner.stroke

        def on_peer_trajectory(msg: JointTrajectoryMsg) -> None:
            rest = AxisState(np.zeros(3), np.zeros(3), np.zeros(3))
            try:
                self.peer_trajectories[peer] = self._accept(msg, joints, stroke, rest)
            except RejectedTrajectoryError:
                self.peer_trajectories.pop(peer, None)  # its own driver rejects it too; stops use the others

        return on_peer_trajectory

    def _on_trajectory(self, msg: JointTrajectoryMsg) -> None:
        try:
            trajectory = self._accept(msg, self.joint_names, self.stroke, self._measured())
            if self.master is not None:
                loading = time.perf_counter()
                self.master.load(trajectory)
                self.get_logger().info(
                    f"tables of {len(trajectory.times)} points loaded in {(time.perf_counter() - loading) * 1e3:.0f} ms, "
                    f"{trajectory.start_time - self._now():.3f} s before the start"
                )
        except (RejectedTrajectoryError, Cia402Error) as error:
            self.get_logger().error(f"trajectory rejected: {error}")
            self.status = (self.status[0], f"trajectory rejected: {error}")
            return
        forwarded = JointTrajectoryMsg(joint_names=list(msg.joint_names), points=list(msg.points))
        forwarded.header = msg.header
        forwarded.header.stamp = time_msg(round(trajectory.start_time * 1e9) + self.epoch_ns)
        with self.lock:
            self.clock, self.authority, self.trajectory, self.armed = StoppingClock(), None, trajectory, False
            if self.master is None:
                self.drive_trajectory_publisher.publish(forwarded)
            self.status = (DriverStatus.FOLLOWING, f"trajectory of {trajectory.times[-1]:.3f} s accepted")

    def _stop_sampler(self, trajectory):
        """The velocity, acceleration and jerk of every axis whose trajectory shares this one's start, on the
        trajectory clock, and their e-stop limits: what design_stop needs."""
        held = {self.positioner: trajectory}
        held.update(
            {name: peer for name, peer in self.peer_trajectories.items() if peer.start_time == trajectory.start_time}
        )
        names = [name for name in self.positioner_names if name in held]
        columns = np.concatenate([3 * self.positioner_names.index(name) + np.arange(3) for name in names])
        sample = trajectory_sampler([held[name] for name in names])
        return sample, self.a_stop[columns], self.j_stop[columns]

    def _follow_stops(self, now: float, clock_now) -> None:
        """Adopt what was heard since the last step; a request becomes a stop this driver designs and announces."""
        heard = [self.heard_stops.popleft() for _ in range(len(self.heard_stops))]
        if self.trajectory is None:
            self.early_stops.extend(command for command in heard if command.ramp is not None)
            return
        start = self.trajectory.start_time
        early = [command for command in self.early_stops if command.ramp.start >= start - STOP_GRID_NS * 1e-9]
        self.early_stops.clear()
        for command in early + heard:
            if command.ramp is None:
                self._request_stop(now, clock_now, f"{command.origin}: {command.reason}")
            elif self.clock.adopt(command, now):
                self._report_stop(command)

    def _report_stop(self, command: StopCommand) -> None:
        reason = f"{command.origin}: {command.reason}"
        self.status = (DriverStatus.STOPPING, f"coordinated stop: {reason}")
        self.get_logger().warning(
            f"coordinated stop ({command.ramp.duration * 1e3:.0f} ms from {command.ramp.start:.3f} s): {reason}"
        )

    def _extend_authority(self, now_ns: int) -> None:
        """Move the authority's end to the newest grid instant authority_lead ahead, designed once per instant."""
        start_ns = authority_start_ns(now_ns, self.authority_lead)
        if self.authority is None or self.authority[0] != start_ns:
            sample, a_stop, j_stop = self._stop_sampler(self.trajectory)
            self.authority = (start_ns, design_stop((start_ns - self.epoch_ns) * 1e-9, sample, a_stop, j_stop))
        self.clock.extend(self.authority[1], (now_ns - self.epoch_ns) * 1e-9, self.trajectory.start_time)

    def _grant(self) -> AuthorityGrant:
        command = self.clock.command
        start = self.trajectory.start_time
        if command is not None:
            return AuthorityGrant(start, command.ramp, True, command.origin, command.reason)
        return AuthorityGrant(start, self.clock.ramp, False)

    def _advance_state(self, now: float) -> None:
        """The status the clock implies: finished at the trajectory's end, holding at a standstill before it."""
        tau = self.clock.state(now)[0]
        if self.clock.stopped(now):
            command = self.clock.command
            why = "movement authority ran out" if command is None else f"{command.origin}: {command.reason}"
            self.status = (DriverStatus.HOLDING, f"stopped on the path: {why}")
            self.trajectory = None
        elif tau >= self.trajectory.end_time:
            self.status = (DriverStatus.IDLE, "trajectory finished")
            self.trajectory = None

    def _control_step(self) -> None:
        with self.lock:
            self._control_step_locked()

    def _control_step_locked(self) -> None:
        clock_now = self.get_clock().now()
        now = (clock_now.nanoseconds - self.epoch_ns) * 1e-9
        self.watchdog_clock.tick(now)
        self._follow_stops(now, clock_now)
        trajectory, grant = self.trajectory, None
        if trajectory is not None:
            if self.clock.command is None:
                self._extend_authority(clock_now.nanoseconds)
            grant = self._grant()
            self.drive_command_publisher.publish(
                drive_command(grant, self.command_sequence, clock_now.nanoseconds, self.epoch_ns)
            )
        else:
            idle = DriveCommand(sequence=self.command_sequence)  # no trajectory: a heartbeat that grants nothing
            idle.header.stamp = clock_now.to_msg()
            self.drive_command_publisher.publish(idle)
        self.command_sequence += 1
        if self.master is not None:
            report = self.master.step(grant)
            if report is not None:
                self._on_drive_report(report)
        self._supervise(now, clock_now)
        if self.trajectory is not None:
            self.speed_scaling = self.clock.state(now)[1]
            self._advance_state(now)
        self._publish_status(clock_now.to_msg(), now)

    def _supervise(self, now: float, clock_now) -> None:
        """Watch the drives' reports and the peers' heartbeats; any fault starts a coordinated stop."""
        clock = self.watchdog_clock
        peer_silence = {peer: clock.silence(peer, heard, now) for peer, (heard, _) in self.peer_commands.items()}
        state = self.drive_state
        feed_silence = None
        if state is not None:
            feed_silence = clock.silence(DRIVE_FEED, seconds(state.header.stamp, self.epoch_ns), now)
        self.longest_silence = max([*peer_silence.values(), feed_silence or 0.0])
        trajectory = self.trajectory
        if trajectory is None or self.clock.command is not None or state is None:
            return
        # just out of a stall of its own, this driver may not have taken its peers' newer commands yet: it waits
        stalled = self.watchdog_clock.stalled_within(now, DEADLINE_GRACE * self.period)
        if not self.armed and now >= trajectory.start_time - ARMING_DEADLINE and not stalled:
            verdict = self._readiness(trajectory, peer_silence, now)
            if isinstance(verdict, str):
                # before the start: it begins about at the start, nothing moves; after it (a silent peer that never
                # took its authority: its drives hold) as soon as the peers can hear it
                lead = AUTHORITY_MARGIN if now < trajectory.start_time else STOP_LEAD
                self._request_stop(now, clock_now, verdict, lead)
                return
            self.armed = verdict
        # Supervision guards the motion: from the trajectory's common start, before which all axes hold.
        if now < trajectory.start_time:
            return
        lost = self._lost_peer(peer_silence, trajectory, now)
        if lost is not None:
            peer, ramp, reason = lost
            others = {name: silence for name, silence in peer_silence.items() if name != peer}
            if (silent := silent_signals(self.limits, others, feed_silence)) is not None:
                reason += f"; also {silent}"
            self._announce_stop(now, ramp, reason)  # stop where the lost driver's drives stop
            return
        if self.master is not None and self._supervise_bus(now, clock_now, feed_silence):
            return
        sampled = seconds(state.header.stamp, self.epoch_ns)
        reason = detect_fault(
            self.limits,
            self.joint_names,
            np.asarray(state.error.positions, dtype=float),
            np.asarray(state.feedback.effort, dtype=float),
            peer_silence,
            feed_silence,
            trajectory.planned_effort(sampled) if sampled >= trajectory.start_time else None,
        )
        if reason is not None:
            self._request_stop(now, clock_now, reason)

    def _readiness(self, trajectory, peer_silence: dict[str, float], now: float) -> bool | str:
        """From ARMING_DEADLINE before trajectory's start: True when this positioner's drives acknowledged an
        authority over it (cia402) and every peer whose trajectory shares its start grants one; why not, when a
        drive has not, or a peer's command stamped after the deadline grants none (it rejected the trajectory, is
        still loading it or never received it), or, from the start on, a peer that never granted one is silent
        beyond the heartbeat timeout; False while a peer's newest command predates the deadline (its newer ones may
        be on their way: DDS delivery here stalls for a few hundred ms under load, which only matters once the
        axes move)."""
        deadline = trajectory.start_time - ARMING_DEADLINE
        waiting = [] if self.master is None else self.master.unarmed()
        undecided = False
        for peer, held in self.peer_trajectories.items():
            if held.start_time != trajectory.start_time:
                continue
            stamp, msg = self.peer_commands.get(peer, (-math.inf, None))
            granting = msg is not None and (msg.stopping or msg.path_deceleration > 0.0)
            if granting and abs(seconds(msg.trajectory_start, self.epoch_ns) - held.start_time) <= SAME_TRAJECTORY:
                continue
            silent = now >= trajectory.start_time and peer_silence.get(peer, math.inf) > self.limits.heartbeat_timeout
            if silent:
                waiting.append(f"{peer}'s driver (silent for {peer_silence[peer] * 1e3:.0f} ms)")
            elif stamp >= deadline:
                waiting.append(f"{peer}'s driver")
            else:
                undecided = True
        if waiting:
            when = (
                "at the start" if now >= trajectory.start_time else f"{ARMING_DEADLINE * 1e3:.0f} ms before the start"
            )
            return f"not ready {when}: no authority taken over the trajectory by " + ", ".join(waiting)
        return not undecided

    def _supervise_bus(self, now: float, clock_now, feed_silence: float) -> bool:
        """cia402: a drive's emergency, fault or following-error bit, or its heartbeat missing, stops the cell; drives
        that cannot be reached (no report for REACHABLE) stop on the authority they acknowledged, which the driver
        announces. True when a stop was started."""
        while self.master.warnings:
            self.get_logger().warning(self.master.warnings.popleft())
        fault = self.master.drive_fault()
        reason, on_path = fault if fault is not None else (None, True)
        heartbeats = {
            f"drive {node.id}": self.watchdog_clock.silence(f"drive {node.id}", (heard - self.epoch_ns) * 1e-9, now)
            for node, heard in zip(self.master.nodes, self.master.heartbeat_times(), strict=True)
        }
        missing = {name: silence for name, silence in heartbeats.items() if silence > self.limits.heartbeat_timeout}
        unreachable = feed_silence > REACHABLE and (missing or feed_silence > self.limits.heartbeat_timeout)
        if unreachable:
            held = self.master.held_ramp()
            why = ", ".join(f"heartbeat of {name} missing for {s * 1e3:.0f} ms" for name, s in missing.items())
            reason = (
                f"drives of {self.positioner} unreachable: no report for {feed_silence * 1e3:.0f} ms"
                + (f", {why}" if why else "")
                + f" (timeout {self.limits.heartbeat_timeout * 1e3:.0f} ms)"
            )
            if held is not None:
                self._announce_stop(now, held, reason + ": they stop on the authority they acknowledged")
                return True
        elif reason is None and (lagging := self._lagging_authority(now)) is not None:
            self._announce_stop(now, *lagging)
            return True
        elif missing and reason is None:
            name, silence = max(missing.items(), key=lambda item: item[1])
            reason = (
                f"heartbeat of {name} ({self.positioner}) missing for {silence * 1e3:.0f} ms "
                f"(timeout {self.limits.heartbeat_timeout * 1e3:.0f} ms)"
            )
        if reason is None:
            return False
        # drives that still follow the path stop later, so that every peer hears the stop before it begins
        self._request_stop(now, clock_now, reason, AUTHORITY_MARGIN if on_path else STOP_LEAD)
        return True

    def _lagging_authority(self, now: float) -> tuple[StopRamp, str] | None:
        """cia402: a drive that will finish its authority within AUTHORITY_MARGIN of now although this driver has
        granted it a later one (its extensions were not taken), and the ramp it follows; None when all keep up."""
        held = self.master.held_ramp()
        granted = self.clock.ramp
        if held is None or granted is None or granted.start <= held.start or held.start - now >= AUTHORITY_MARGIN:
            return None
        return held, (
            f"drives of {self.positioner} hold an authority whose ramp begins in {(held.start - now) * 1e3:.0f} ms "
            f"although one {(granted.start - held.start) * 1e3:.0f} ms later was granted: they stop on it"
        )

    def _lost_peer(self, peer_silence: dict[str, float], trajectory, now: float) -> tuple[str, StopRamp, str] | None:
        """A peer driver whose drives are about to finish their authority over this trajectory, the ramp they
        follow and why: its heartbeat silent beyond the timeout, or its authority's ramp due within AUTHORITY_MARGIN
        of now on the wall clock (the deadline its drives keep, however long this driver was itself held off). The
        one whose ramp ends first, of several."""
        lost = []
        for peer, (_, msg) in self.peer_commands.items():
            if msg.path_deceleration <= 0.0 or msg.stopping:
                continue  # it grants nothing, or it stops on a ramp it has announced (PathStop)
            if abs(seconds(msg.trajectory_start, self.epoch_ns) - trajectory.start_time) > SAME_TRAJECTORY:
                continue
            due = seconds(msg.ramp_start, self.epoch_ns) - now
            # just after a stall of its own this driver may not have taken the peer's newer commands from its queue
            # yet: it waits DEADLINE_GRACE loops for them, which the margin allows
            grace = DEADLINE_GRACE * self.period if self.watchdog_clock.stalled_within(now, 2 * self.period) else 0.0
            if peer_silence[peer] > self.limits.heartbeat_timeout or due < AUTHORITY_MARGIN - grace:
                reason = (
                    f"heartbeat of {peer} missing for {peer_silence[peer] * 1e3:.0f} ms (timeout "
                    f"{self.limits.heartbeat_timeout * 1e3:.0f} ms): its drives end their authority in {due * 1e3:.0f} ms"
                )
                lost.append((peer, authority_grant(msg, self.epoch_ns).ramp, reason))
        return min(lost, key=lambda item: item[1].standstill, default=None)

    def _request_stop(self, now: float, clock_now, reason: str, lead: float = STOP_LEAD) -> None:
        """Design the shortest stop within every known axis' e-stop limits, to begin at ramp_start_ns (lead from
        now, on the common grid); announce it and follow it."""
        if self.clock.command is not None:
            return
        start_ns = ramp_start_ns(clock_now.nanoseconds, lead)
        sample, a_stop, j_stop = self._stop_sampler(self.trajectory)
        ramp = design_stop((start_ns - self.epoch_ns) * 1e-9, sample, a_stop, j_stop, STOP_TIGHTENING)
        self._announce_stop(now, ramp, reason)

    def _announce_stop(self, now: float, ramp: StopRamp, reason: str) -> None:
        """Publish ramp as the cell's coordinated stop and follow it."""
        if self.clock.command is not None:
            return
        start_ns = round(ramp.start * 1e9) + self.epoch_ns
        msg = PathStopMsg(
            origin=self.get_fully_qualified_name(),
            reason=reason,
            stop_duration=ramp.duration,
            path_deceleration=ramp.deceleration,
            path_jerk=ramp.jerk,
            trajectory_acceleration=ramp.trajectory_acceleration,
        )
        msg.header.stamp = Time(nanoseconds=start_ns).to_msg()
        self.stop_publisher.publish(msg)
        start = seconds(msg.header.stamp, self.epoch_ns)
        command = StopCommand(StopRamp(start, *ramp.shape), msg.origin, reason)
        if self.clock.adopt(command, now):
            self._report_stop(command)

    def _publish_status(self, stamp, now: float) -> None:
        status = DriverStatus(
            positioner=self.positioner,
            sequence=self.sequence,
            state=self.status[0],
            message=self.status[1],
            longest_silence=self.longest_silence,
        )
        self.sequence += 1
        status.header.stamp = stamp
        trajectory = self.trajectory
        status.trajectory_time = -1.0 if trajectory is None else now - trajectory.start_time
        self.status_publisher.publish(status)
        self._report_diagnostics(status)

    def _report_diagnostics(self, status: DriverStatus) -> None:
        """ERROR while a coordinated stop runs or when the drives were not brought up; WARN when holding after a
        stop, after a rejected trajectory or with less than half the heartbeat timeout left; else OK."""
        margin = self.limits.heartbeat_timeout - status.longest_silence
        level = {DriverStatus.STOPPING: ERROR, DriverStatus.HOLDING: WARN}.get(status.state, OK)
        message = f"{STATE_NAMES[status.state]}: {status.message}"
        if "not brought up" in status.message:
            level = ERROR
        elif level == OK and "rejected" in status.message:
            level = WARN
        if margin < 0.5 * self.limits.heartbeat_timeout:
            level = max(level, WARN)
            message += f"; heartbeat margin {margin * 1e3:.0f} ms"
        state = self.drive_state
        following_error = 0.0 if state is None else float(np.abs(state.error.positions).max(initial=0.0))
        self.diagnostics.update(
            level,
            message,
            {
                "backend": self.backend,
                "state": STATE_NAMES[status.state],
                "heartbeat_margin_s": f"{margin:.3f}",
                "following_error_m": f"{following_error:.3e}",
                "loop_overruns": self.loop.overruns,
                "trajectory_time_s": f"{status.trajectory_time:.3f}",
            },
        )

    def destroy_node(self):
        self.loop.stop()
        if self.master is not None:
            self.closing.set()
            self.master.close()
        return super().destroy_node()


def main(args=None):
    run_node(AxisDriverNode, args)


if __name__ == "__main__":
    main()
