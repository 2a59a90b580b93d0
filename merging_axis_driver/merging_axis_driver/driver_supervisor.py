"""One positioner driver's decisions, ROS-free: its state machine, the movement authority it grants, the stops it
follows, and its supervision of its drives and its peers. Fed with timestamps and what was heard (trajectories,
peers' commands, stops, the drives' reports); each control step returns the grant to send to the drives and the
stops to announce. Times are s after epoch_ns on the common clock; forces N; lengths m.

States: IDLE (no trajectory) -> FOLLOWING (a trajectory accepted) -> IDLE (finished) or STOPPING (a coordinated
stop followed) -> HOLDING (at a standstill on the path; a new trajectory is needed)."""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass, field
from enum import Enum, IntEnum
from typing import Protocol

import numpy as np

from merging_core.common_clock import seconds_after
from merging_core.joint_trajectory import AxisState, JointTrajectory
from merging_core.movement_authority import (
    AUTHORITY_MARGIN,
    SAME_TRAJECTORY,
    AuthorityGrant,
    HeardCommand,
    authority_start_ns,
)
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
from merging_core.system_model import SystemModel
from merging_core.watchdog_clock import WatchdogClock

from .supervision import SupervisionLimits, detect_fault, silent_signals

DRIVE_FEED = "drive feed"  # the watched signal of this driver's own drives
REACHABLE = 0.1  # s: drives whose reports are older than this cannot be told to stop
DEADLINE_GRACE = 2  # loop periods a driver just out of a stall waits for a peer's queued commands
# s before a trajectory's start by which every driver grants authority over it: a peer's command stamped later that
# grants none means it is not ready (the stop then begins about at the start, AUTHORITY_MARGIN after the verdict)
ARMING_DEADLINE = 0.3
EARLY_STOPS_KEPT = 8  # stops heard before this driver accepted its trajectory, kept for it


class DriverState(IntEnum):
    """merging_interfaces/DriverStatus's states, same numbers."""

    IDLE = 0
    FOLLOWING = 1
    STOPPING = 2
    HOLDING = 3


class Condition(Enum):
    """What the status message reports beyond the state, for the diagnostics level."""

    NORMAL = "normal"
    REJECTED = "rejected"  # the newest trajectory was rejected
    NOT_BROUGHT_UP = "not brought up"  # the drives could not be brought up


class StopCause(Enum):
    """Why a driver announces a coordinated stop (the fault table's rows)."""

    REQUESTED = "requested"  # a PathStop request (a cancel, the panel's Stop)
    NOT_READY = "not ready"  # drives or a peer took no authority over the trajectory before its start
    PEER_LOST = "peer lost"  # a peer's heartbeat silent, or its authority due within AUTHORITY_MARGIN
    DRIVES_UNREACHABLE = "drives unreachable"  # no report from this driver's drives: they stop on their authority
    AUTHORITY_LAGGING = "authority lagging"  # the drives hold an authority older than the one granted
    DRIVE_FAULT = "drive fault"  # an emergency or a fault bit
    DRIVE_HEARTBEAT = "drive heartbeat"  # a drive's heartbeat missing while its reports come
    SUPERVISION = "supervision"  # following error, silence, force limit or force departure (supervision.py)


@dataclass(frozen=True)
class Status:
    state: DriverState
    message: str
    condition: Condition = Condition.NORMAL


@dataclass(frozen=True)
class DriveSample:
    """The drives' newest report: when they sampled it, their actual positions, following errors and forces."""

    stamp: float
    position: np.ndarray  # (3,) m
    following_error: np.ndarray  # (3,) m, demand - actual
    force: np.ndarray  # (3,) N


@dataclass(frozen=True)
class Announcement:
    """A coordinated stop this driver decided: to publish as the cell's PathStop and to follow."""

    ramp: StopRamp
    reason: str
    cause: StopCause


class DriveMonitor(Protocol):
    """What a backend knows of its drives beyond their reports. watches_bus: whether it watches a bus of its own
    (heartbeats, emergencies, the authority the drives acknowledged); without one, the drives' reports are all
    there is to watch (the simulated drives)."""

    watches_bus: bool

    def drive_fault(self) -> tuple[str, bool] | None:
        """(why, whether the drives still follow the path), once per fault, or None."""

    def heartbeat_times(self) -> dict[str, int]:
        """Drive name -> ns of its newest heartbeat."""

    def held_ramp(self) -> StopRamp | None:
        """The earliest authority ramp the drives acknowledged holding, None if unknown."""

    def unarmed(self) -> list[str]:
        """The drives that acknowledged no authority over the loaded trajectory."""


@dataclass
class DriverSupervisor:
    """The driver of one positioner (positioner: its name) in model's cell, looping every period s."""

    model: SystemModel
    positioner: str
    period: float
    epoch_ns: int
    origin: str  # who announces this driver's stops (its node's name)
    status: Status = Status(DriverState.IDLE, "no trajectory")
    trajectory: JointTrajectory | None = None
    peer_trajectories: dict[str, JointTrajectory] = field(default_factory=dict)
    peer_commands: dict[str, HeardCommand] = field(default_factory=dict)
    drive_sample: DriveSample | None = None
    longest_silence: float = 0.0  # s, the longest current silence of a watched signal
    speed_scaling: float = 1.0  # the trajectory clock's rate at the last control step

    def __post_init__(self):
        names = [p.name for p in self.model.positioners]
        index = names.index(self.positioner)
        positioner = self.model.positioners[index]
        self.positioner_names, self.joint_names, self.stroke = names, positioner.joint_names, positioner.stroke
        # e-stop limits of all 12 axes, in model.joint_names order: a coordinated stop keeps every axis within them
        self.a_stop, self.j_stop = self.model.axis_limit("a_stop"), self.model.axis_limit("j_stop")
        self.limits = SupervisionLimits.of(self.model.supervision, np.array([a.f_max for a in positioner.axes]))
        self.authority_lead = self.model.supervision.authority_lead
        self.clock = StoppingClock()
        self.authority: tuple[int, StopRamp] | None = None  # (ramp start ns, ramp): the newest authority designed
        self.heard_stops: collections.deque[StopCommand] = collections.deque()  # heard, not yet adopted
        # stops heard while this driver held no trajectory: a stop of the next one, announced while its drives loaded
        self.early_stops: collections.deque[StopCommand] = collections.deque(maxlen=EARLY_STOPS_KEPT)
        self.armed = False  # whether the drives and every peer took authority over the trajectory before its start
        self.watchdog_clock = WatchdogClock(self.period)
        self.announced: list[Announcement] = []  # the stops this step decided (to publish)
        self.adopted: list[StopCommand] = []  # the stops this step began to follow (to log)

    # -- what was heard (any thread; the node serialises accept with the control step)

    def measured(self) -> AxisState:
        """The drives' newest actual state (at rest before their first report: the drives hold)."""
        sample = self.drive_sample
        return AxisState(np.zeros(3) if sample is None else sample.position, np.zeros(3), np.zeros(3))

    def accept(self, trajectory: JointTrajectory) -> None:
        """A trajectory accepted and handed to the drives replaces the running one."""
        self.clock, self.authority, self.trajectory, self.armed = StoppingClock(), None, trajectory, False
        self.status = Status(DriverState.FOLLOWING, f"trajectory of {trajectory.times[-1]:.3f} s accepted")

    def reject(self, why: str) -> None:
        self.status = Status(self.status.state, f"trajectory rejected: {why}", Condition.REJECTED)

    def not_brought_up(self, why: str) -> None:
        self.status = Status(DriverState.IDLE, f"drives not brought up: {why}", Condition.NOT_BROUGHT_UP)

    def hear_stop(self, command: StopCommand) -> None:
        self.heard_stops.append(command)

    # -- the control step

    def command(self, now_ns: int) -> AuthorityGrant | None:
        """Start of a control step: adopt the stops heard, extend the authority; the grant for the drives (None
        without a trajectory: the drives' command is then a heartbeat that grants nothing)."""
        self.announced, self.adopted = [], []
        now = seconds_after(now_ns, self.epoch_ns)
        self.watchdog_clock.tick(now)
        self._follow_stops(now, now_ns)
        if self.trajectory is None:
            return None
        if self.clock.command is None:
            self._extend_authority(now_ns)
        command, start = self.clock.command, self.trajectory.start_time
        if command is not None:
            return AuthorityGrant(start, command.ramp, True, command.origin, command.reason)
        return AuthorityGrant(start, self.clock.ramp, False)

    def supervise(self, now_ns: int, monitor: DriveMonitor) -> list[Announcement]:
        """End of a control step, after the drives' report: supervise, advance the state; the stops decided in
        this step (to publish; self.adopted: those it began to follow)."""
        now = seconds_after(now_ns, self.epoch_ns)
        self._supervise(now, now_ns, monitor)
        if self.trajectory is not None:
            self.speed_scaling = self.clock.state(now)[1]
            self._advance_state(now)
        return self.announced

    def trajectory_time(self, now_ns: int) -> float:
        """s since the trajectory's start, -1 without one."""
        trajectory = self.trajectory
        return -1.0 if trajectory is None else seconds_after(now_ns, self.epoch_ns) - trajectory.start_time

    def _stop_sampler(self, trajectory: JointTrajectory):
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

    def _follow_stops(self, now: float, now_ns: int) -> None:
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
                self._request_stop(now, now_ns, f"{command.origin}: {command.reason}", StopCause.REQUESTED)
            elif self.clock.adopt(command, now):
                self._stopping(command)

    def _stopping(self, command: StopCommand) -> None:
        self.status = Status(DriverState.STOPPING, f"coordinated stop: {command.origin}: {command.reason}")
        self.adopted.append(command)

    def _extend_authority(self, now_ns: int) -> None:
        """Move the authority's end to the newest grid instant authority_lead ahead, designed once per instant."""
        start_ns = authority_start_ns(now_ns, self.authority_lead)
        if self.authority is None or self.authority[0] != start_ns:
            sample, a_stop, j_stop = self._stop_sampler(self.trajectory)
            self.authority = (start_ns, design_stop(seconds_after(start_ns, self.epoch_ns), sample, a_stop, j_stop))
        self.clock.extend(self.authority[1], seconds_after(now_ns, self.epoch_ns), self.trajectory.start_time)

    def _advance_state(self, now: float) -> None:
        """The state the clock implies: finished at the trajectory's end, holding at a standstill before it."""
        tau = self.clock.state(now)[0]
        if self.clock.stopped(now):
            command = self.clock.command
            why = "movement authority ran out" if command is None else f"{command.origin}: {command.reason}"
            self.status = Status(DriverState.HOLDING, f"stopped on the path: {why}")
            self.trajectory = None
        elif tau >= self.trajectory.end_time:
            self.status = Status(DriverState.IDLE, "trajectory finished")
            self.trajectory = None

    def _supervise(self, now: float, now_ns: int, monitor: DriveMonitor) -> None:
        """Watch the drives' reports and the peers' heartbeats; any fault starts a coordinated stop."""
        clock = self.watchdog_clock
        peer_silence = {peer: clock.silence(peer, heard.stamp, now) for peer, heard in self.peer_commands.items()}
        sample = self.drive_sample
        feed_silence = None if sample is None else clock.silence(DRIVE_FEED, sample.stamp, now)
        self.longest_silence = max([*peer_silence.values(), feed_silence or 0.0])
        trajectory = self.trajectory
        if trajectory is None or self.clock.command is not None or sample is None:
            return
        # just out of a stall of its own, this driver may not have taken its peers' newer commands yet: it waits
        stalled = clock.stalled_within(now, DEADLINE_GRACE * self.period)
        if not self.armed and now >= trajectory.start_time - ARMING_DEADLINE and not stalled:
            verdict = self._readiness(trajectory, peer_silence, now, monitor)
            if isinstance(verdict, str):
                # before the start: it begins about at the start, nothing moves; after it (a silent peer that never
                # took its authority: its drives hold) as soon as the peers can hear it
                lead = AUTHORITY_MARGIN if now < trajectory.start_time else STOP_LEAD
                self._request_stop(now, now_ns, verdict, StopCause.NOT_READY, lead)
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
            self._announce(now, ramp, reason, StopCause.PEER_LOST)  # stop where the lost driver's drives stop
            return
        if monitor.watches_bus and self._supervise_drives(now, now_ns, feed_silence, monitor):
            return
        reason = detect_fault(
            self.limits,
            self.joint_names,
            sample.following_error,
            sample.force,
            peer_silence,
            feed_silence,
            trajectory.planned_effort(sample.stamp) if sample.stamp >= trajectory.start_time else None,
        )
        if reason is not None:
            self._request_stop(now, now_ns, reason, StopCause.SUPERVISION)

    def _readiness(self, trajectory, peer_silence: dict[str, float], now: float, monitor) -> bool | str:
        """From ARMING_DEADLINE before trajectory's start: True when this positioner's drives acknowledged an
        authority over it and every peer whose trajectory shares its start grants one; why not, when a drive has
        not, or a peer's command stamped after the deadline grants none (it rejected the trajectory, is still
        loading it or never received it), or, from the start on, a peer that never granted one is silent beyond the
        heartbeat timeout; False while a peer's newest command predates the deadline (its newer ones may be on
        their way: DDS delivery stalls for a few hundred ms under load, which only matters once the axes move)."""
        deadline = trajectory.start_time - ARMING_DEADLINE
        waiting = list(monitor.unarmed())
        undecided = False
        for peer, held in self.peer_trajectories.items():
            if held.start_time != trajectory.start_time:
                continue
            heard = self.peer_commands.get(peer)
            granting = heard is not None and (heard.stopping or heard.grants)
            if granting and abs(heard.trajectory_start - held.start_time) <= SAME_TRAJECTORY:
                continue
            silent = now >= trajectory.start_time and peer_silence.get(peer, math.inf) > self.limits.heartbeat_timeout
            if silent:
                waiting.append(f"{peer}'s driver (silent for {peer_silence[peer] * 1e3:.0f} ms)")
            elif heard is not None and heard.stamp >= deadline:
                waiting.append(f"{peer}'s driver")
            else:
                undecided = True
        if waiting:
            when = (
                "at the start" if now >= trajectory.start_time else f"{ARMING_DEADLINE * 1e3:.0f} ms before the start"
            )
            return f"not ready {when}: no authority taken over the trajectory by " + ", ".join(waiting)
        return not undecided

    def _supervise_drives(self, now: float, now_ns: int, feed_silence: float, monitor: DriveMonitor) -> bool:
        """A drive's emergency, fault or following-error bit, or its heartbeat missing, stops the cell; drives that
        cannot be reached (no report for REACHABLE) stop on the authority they acknowledged, which the driver
        announces. True when a stop was started."""
        fault = monitor.drive_fault()
        reason, on_path = fault if fault is not None else (None, True)
        cause = StopCause.DRIVE_FAULT
        heartbeats = {
            name: self.watchdog_clock.silence(name, seconds_after(heard, self.epoch_ns), now)
            for name, heard in monitor.heartbeat_times().items()
        }
        missing = {name: silence for name, silence in heartbeats.items() if silence > self.limits.heartbeat_timeout}
        timeout = f"(timeout {self.limits.heartbeat_timeout * 1e3:.0f} ms)"
        if feed_silence > REACHABLE and (missing or feed_silence > self.limits.heartbeat_timeout):
            held = monitor.held_ramp()
            why = ", ".join(f"heartbeat of {name} missing for {s * 1e3:.0f} ms" for name, s in missing.items())
            reason = (
                f"drives of {self.positioner} unreachable: no report for {feed_silence * 1e3:.0f} ms"
                + (f", {why}" if why else "")
                + f" {timeout}"
            )
            if held is not None:
                reason += ": they stop on the authority they acknowledged"
                self._announce(now, held, reason, StopCause.DRIVES_UNREACHABLE)
                return True
        elif reason is None and (lagging := self._lagging_authority(now, monitor)) is not None:
            self._announce(now, *lagging, StopCause.AUTHORITY_LAGGING)
            return True
        elif missing and reason is None:
            name, silence = max(missing.items(), key=lambda item: item[1])
            reason = f"heartbeat of {name} ({self.positioner}) missing for {silence * 1e3:.0f} ms {timeout}"
            cause = StopCause.DRIVE_HEARTBEAT
        if reason is None:
            return False
        # drives that still follow the path stop later, so that every peer hears the stop before it begins
        self._request_stop(now, now_ns, reason, cause, AUTHORITY_MARGIN if on_path else STOP_LEAD)
        return True

    def _lagging_authority(self, now: float, monitor: DriveMonitor) -> tuple[StopRamp, str] | None:
        """Drives that will finish their authority within AUTHORITY_MARGIN of now although this driver has granted
        them a later one (their extensions were not taken), and the ramp they follow; None when all keep up."""
        held = monitor.held_ramp()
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
        for peer, heard in self.peer_commands.items():
            if not heard.grants or heard.stopping:
                continue  # it grants nothing, or it stops on a ramp it has announced (PathStop)
            if abs(heard.trajectory_start - trajectory.start_time) > SAME_TRAJECTORY:
                continue
            due = heard.ramp_start - now
            # just after a stall of its own this driver may not have taken the peer's newer commands from its queue
            # yet: it waits DEADLINE_GRACE loops for them, which the margin allows
            grace = DEADLINE_GRACE * self.period if self.watchdog_clock.stalled_within(now, 2 * self.period) else 0.0
            if peer_silence[peer] > self.limits.heartbeat_timeout or due < AUTHORITY_MARGIN - grace:
                reason = (
                    f"heartbeat of {peer} missing for {peer_silence[peer] * 1e3:.0f} ms (timeout "
                    f"{self.limits.heartbeat_timeout * 1e3:.0f} ms): its drives end their authority in {due * 1e3:.0f} ms"
                )
                lost.append((peer, heard.grant().ramp, reason))
        return min(lost, key=lambda item: item[1].standstill, default=None)

    def _request_stop(self, now: float, now_ns: int, reason: str, cause: StopCause, lead: float = STOP_LEAD) -> None:
        """Design the shortest stop within every known axis' e-stop limits, to begin at ramp_start_ns (lead from
        now, on the common grid); announce it and follow it."""
        if self.clock.command is not None:
            return
        start_ns = ramp_start_ns(now_ns, lead)
        sample, a_stop, j_stop = self._stop_sampler(self.trajectory)
        ramp = design_stop(seconds_after(start_ns, self.epoch_ns), sample, a_stop, j_stop, STOP_TIGHTENING)
        self._announce(now, ramp, reason, cause)

    def _announce(self, now: float, ramp: StopRamp, reason: str, cause: StopCause) -> None:
        """ramp as the cell's coordinated stop, its start in whole ns as the PathStop carries it; followed."""
        if self.clock.command is not None:
            return
        ramp = StopRamp(round(ramp.start * 1e9) * 1e-9, *ramp.shape)
        self.announced.append(Announcement(ramp, reason, cause))
        command = StopCommand(ramp, self.origin, reason)
        if self.clock.adopt(command, now):
            self._stopping(command)
