"""Start the system's nodes as separate processes and stop them cleanly (SIGINT, then wait; exit codes kept)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

from merging_core.pose import Pose
from merging_core.system_model import SystemModel
from merging_ros.backends import DEFAULT_BACKEND, Backend, backend_of
from merging_ros.dds_environment import dds_environment
from merging_ros.process_signals import prepare_node_process
from merging_sim.can_bus_host import LOOPBACK, remote_channel


def cpu_partition() -> tuple[set[int], set[int]]:
    """(control CPUs, other CPUs): the simulated cell, which executes the motion, runs on the last CPU this process
    may use, the recorder and clients on the rest (all CPUs on a single-CPU machine); the drivers alternate between
    the two (System) at a real-time priority above the cell's: a driver's step is bounded and its lateness is a
    fault its peers stop on, while the cell catches a delay up in simulated time (its drives keep their authority
    through the gap). The planner, at normal priority, may run on every CPU: the real-time threads preempt it, and
    it answers a PlanMerge in the control CPU's idle time too (docs/realtime.md: why, and what was measured)."""
    cpus = sorted(os.sched_getaffinity(0))
    control = {cpus[-1]}
    return control, set(cpus[:-1]) or control


@dataclass
class NodeProcess:
    name: str
    command: list[str]
    log_dir: Path
    cpus: set[int] | None = None  # CPU affinity of every thread of the process; None inherits this process's
    package: str = ""  # the ROS package of command[0] (for a launch file on a full ROS install)
    prefix: list[str] = field(default_factory=list)  # what runs the command elsewhere, e.g. ip netns exec <host>
    environment: dict[str, str] = field(default_factory=dict)  # set for the process, over this process's own
    process: subprocess.Popen | None = None
    returncode: int | None = None

    def start(self) -> None:
        self.log = (self.log_dir / f"{self.name}.log").open("w")
        cpus = self.cpus

        def prepare_child() -> None:
            prepare_node_process()
            if cpus is not None:
                os.sched_setaffinity(0, cpus)

        environment = dds_environment({**os.environ, **self.environment})
        self.process = subprocess.Popen(
            [*self.prefix, *self.command],
            stdout=self.log,
            stderr=subprocess.STDOUT,
            env=environment,
            preexec_fn=prepare_child,
        )

    def stop(self, timeout: float = 15.0) -> int:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGCONT)  # in case it was silenced with SIGSTOP
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.log.close()
        self.returncode = self.process.returncode
        return self.returncode

    def output(self) -> str:
        return (self.log_dir / f"{self.name}.log").read_text()


def _list(values) -> str:
    return "[" + ", ".join(repr(float(v)) for v in values) + "]"


def free_ports(count: int) -> list[int]:
    """count TCP ports on the loopback interface that are free now."""
    sockets = [socket.socket() for _ in range(count)]
    for s in sockets:
        s.bind((LOOPBACK, 0))
    ports = [s.getsockname()[1] for s in sockets]
    for s in sockets:
        s.close()
    return ports


@dataclass
class System:
    """Every node of the cell, one process each: recorder first, planner last; stopped in reverse order."""

    model: SystemModel
    system_file: str
    initial: Pose
    bag_root: Path
    run_name: str
    log_dir: Path
    drive_faults: list[str] = field(default_factory=list)  # simulated drive faults (see injection.drive_faults)
    backend: str = DEFAULT_BACKEND  # how the drivers reach the drives (merging_ros.backends; cia402: emulated buses)
    drive_profile: str = ""  # cia402: table or csp ('' = the system file's canopen.profile)
    namespace: str = "/"  # the cell's namespace: every node and topic under it, by remapping alone
    # process name -> the command prefix that starts it on its host (e.g. ip netns exec <namespace>); the environment
    # of every process (e.g. DDS discovery across hosts: ROS_DISCOVERY_SERVER)
    launch_prefix: dict[str, list[str]] = field(default_factory=dict)
    environment: dict[str, str] = field(default_factory=dict)
    # the operator panel (merging-panel) on 127.0.0.1:panel_port when set, its token file (Execute/Stop) if any
    panel_port: int | None = None
    panel_token_file: Path | None = None
    # measurement-assisted alignment: a simulated laser tracker and the pose estimator; the simulated cell's
    # calibration errors (m, per coordinate of each ball joint and axis base) from seed (also the tracker's noise)
    measured: bool = False
    calibration_error: float = 0.0
    seed: int = 0
    blocked_targets: tuple[str, ...] = ()
    nodes: list[NodeProcess] = field(default_factory=list)
    caller_cpus: set[int] = field(default_factory=set)  # the calling process's CPUs before start()

    def __post_init__(self):
        self.backend = backend_of(self.backend)
        control_cpus, self.other_cpus = cpu_partition()
        other_cpus = self.other_cpus
        cell = self.namespace.rstrip("/")
        in_cell = ["-r", f"__ns:={cell or '/'}"]
        system_file = ["-p", f"system_file:={self.system_file}"]
        sim = ["-p", f"initial_pose:={_list([*self.initial.position, *self.initial.quaternion])}"]
        if self.drive_faults:
            sim += ["-p", "faults:=[" + ", ".join(repr(fault) for fault in self.drive_faults) + "]"]
        names = [positioner.name for positioner in self.model.positioners]
        channels = {}
        if self.backend is Backend.CIA402:
            ports = free_ports(len(names))
            channels = {name: remote_channel(port) for name, port in zip(names, ports, strict=True)}
            # 12 drives, one per axis, cost the loop 3 x the trajectory sampling of the sim backend's 4: at 50 Hz
            # (sub-steps still 1 ms) it samples each drive once per 20 ms
            sim += [
                "-p",
                f"backend:={Backend.CIA402}",
                "-p",
                "can_interface:=remote",
                "-p",
                "rate:=50.0",
                "-p",
                "drive_state_divider:=1",
            ]
            drive_profile = ["-p", f"drive_profile:={self.drive_profile}"] if self.drive_profile else []
            sim += drive_profile
            sim += ["-p", "can_channels:=[" + ", ".join(repr(c) for c in channels.values()) + "]"]
        self.nodes.append(
            NodeProcess(
                "recorder",
                [
                    "recorder_node",
                    "--ros-args",
                    *in_cell,
                    "-p",
                    f"bag_root:={self.bag_root}",
                    "-p",
                    f"run_name:={self.run_name}",
                ],
                self.log_dir,
                other_cpus,
                "merging_bringup",
            )
        )
        self.nodes.append(
            NodeProcess(
                "cell_view",
                ["cell_view_node", "--ros-args", *in_cell, *system_file],
                self.log_dir,
                other_cpus,
                "merging_bringup",
            )
        )
        if channels:
            bus_host = ["merging-can-bus", "--names", *names, "--ports", *(str(p) for p in ports)]
            bus_host += ["--log-dir", str(self.bag_directory / "can"), "--realtime-priority", "20"]
            self.nodes.append(NodeProcess("can_bus", bus_host, self.log_dir, other_cpus, "merging_sim"))
        if self.calibration_error > 0.0:
            sim += ["-p", f"calibration_error:={self.calibration_error!r}", "-p", f"calibration_seed:={self.seed}"]
        if self.measured:
            tracker = ["-p", f"seed:={self.seed}"]
            if self.blocked_targets:
                tracker += ["-p", "blocked_targets:=[" + ", ".join(repr(t) for t in self.blocked_targets) + "]"]
            for name, command in (
                ("laser_tracker", ["laser_tracker_node", "--ros-args", *in_cell, *system_file, *tracker]),
                ("pose_estimator", ["pose_estimator_node", "--ros-args", *in_cell, *system_file]),
            ):
                package = "merging_sim" if name == "laser_tracker" else "merging_metrology"
                self.nodes.append(NodeProcess(name, command, self.log_dir, other_cpus, package))
        self.nodes.append(
            NodeProcess(
                "part_sim",
                ["part_sim_node", "--ros-args", *in_cell, *system_file, *sim, "-p", "realtime_priority:=25"],
                self.log_dir,
                control_cpus,
                "merging_sim",
            )
        )
        for index, positioner in enumerate(self.model.positioners):
            arguments = ["-r", f"__ns:={cell}/{positioner.name}", "-p", f"positioner:={positioner.name}"]
            arguments += ["-p", "realtime_priority:=30"]
            if channels:
                arguments += ["-p", f"backend:={Backend.CIA402}", "-p", "can_interface:=remote"]
                arguments += ["-p", f"can_channel:={channels[positioner.name]}"]
                arguments += drive_profile
            self.nodes.append(
                NodeProcess(
                    f"driver_{positioner.name}",
                    ["axis_driver_node", "--ros-args", *system_file, *arguments],
                    self.log_dir,
                    control_cpus if index % 2 == 0 else other_cpus,
                    "merging_axis_driver",
                )
            )
        if self.panel_port is not None:
            panel = ["merging-panel", "--port", str(self.panel_port), "--bags", str(self.bag_root)]
            panel += ["--config", self.system_file]
            panel += [] if self.panel_token_file is None else ["--token-file", str(self.panel_token_file)]
            self.nodes.append(
                NodeProcess("panel", [*panel, "--ros-args", *in_cell], self.log_dir, other_cpus, "merging_panel")
            )
        self.nodes.append(
            NodeProcess(
                "planner",
                ["planner_node", "--ros-args", *in_cell, *system_file],
                self.log_dir,
                other_cpus | control_cpus,
                "merging_planner_node",
            )
        )
        for node in self.nodes:
            node.prefix, node.environment = self.launch_prefix.get(node.name, []), self.environment

    @property
    def panel_address(self) -> str | None:
        return None if self.panel_port is None else f"http://127.0.0.1:{self.panel_port}/"

    @property
    def bag_directory(self) -> Path:
        return self.bag_root / self.run_name

    def start(self) -> None:
        """Start every node; the calling process (a client) then leaves the control CPU as well, until stop()."""
        for node in self.nodes:
            node.start()
        self.caller_cpus = os.sched_getaffinity(0)
        os.sched_setaffinity(0, self.other_cpus)

    def stop(self) -> dict[str, int]:
        """Stop every node (exit codes by name) and give the calling process its CPUs back (a test process that
        starts cells one after the other would otherwise start every later one on a single CPU)."""
        codes = {node.name: node.stop() for node in reversed(self.nodes)}
        os.sched_setaffinity(0, self.caller_cpus)
        return codes

    def node(self, name: str) -> NodeProcess:
        return next(node for node in self.nodes if node.name == name)

    def crashed(self, expected: set[str] = frozenset()) -> list[str]:
        """Processes that ended although not killed on purpose (expected)."""
        return [node.name for node in self.nodes if node.process.poll() is not None and node.name not in expected]
