"""Coordinated path-consistent stop within the e-stop limits, ROS-free, SI units, times in s of the common clock.

Every driver slows its trajectory clock tau (rate kappa = dtau/dt, 1 while following) to standstill along the
planned rigid-body path, so each axis q(tau) sees v = q' kappa, a = q'' kappa^2 + q' kappa_dot and
j = q''' kappa^3 + 3 q'' kappa kappa_dot + q' kappa_ddot (q', q'', q''' the trajectory's own v, a, jerk).

- StopRamp: the common ramp, kappa from 1 to 0 with |kappa_dot| <= deceleration, |kappa_ddot| <= jerk.
- design_stop: the shortest such ramp that keeps every known axis within a_stop and j_stop, from the trajectories.
- join_ramp: a driver that hears a stop after its ramp began (or is already on another ramp) joins it from its own
  clock state and reaches the same standstill point on the path, without a jump.
- StoppingClock: one driver's trajectory clock; of all the stops it hears, the earliest standstill wins, so drivers
  that detect faults independently still stand still at one point of the path.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import ruckig

from .time_scaling import JerkPhases
from .trajectory_interpolation import QuinticSpline

# s from the detection to the start of the ramp: the latency budget for every peer to hear the stop before its
# ramp begins (design ~1 ms, DDS delivery, the peer's executor and its next loop step on a shared control core;
# measured here up to ~50 ms on a fresh CI run). A peer that is later still joins the ramp and must brake harder.
# Ramps start on a STOP_GRID of the common clock: drivers that detect a fault independently within one grid
# interval design the same ramp from the same trajectories.
STOP_LEAD = 0.06
STOP_GRID_NS = 10_000_000
# relative: a designed ramp stays this far inside a_stop and j_stop, room for drivers that join it a little late
DESIGN_MARGIN = 1e-3
JOIN_SCALES = (1.0 / (1.0 - DESIGN_MARGIN)) * 1.02 ** np.arange(
    0, 240
)  # a join's limits over the ramp's, tried in turn
DESIGN_RATE = 1000.0  # Hz at which a candidate ramp is checked against every axis' e-stop limits
DESIGN_PASSES = 4  # at most this many bounds and this many checks per design
DESIGN_SAMPLES = 100  # at least this many samples per candidate ramp (a slow path stops within milliseconds)
BOUNDARY_SIDE = 1e-9  # s: the peaks sit where kappa_ddot jumps; both sides are checked
SAME_STANDSTILL = 1e-9  # s: standstills this close are the same (equal designs on clocks of other epochs)
RESTING_SPEED = 1e-9  # m/s: an axis slower than this sets no bound on the ramp
STOP_TIGHTENING = 8  # checked steps a fault's stop design takes towards the e-stop limits (~3 ms of one core)
TIGHTEN_GROWTH = 4.0  # at most this factor on deceleration and jerk per tightening step
TIGHTEN_TOLERANCE = 2e-3  # relative room below which tightening ends
TRACKING_ROOM = 1e-6  # relative: a tracking ramp's design stays this far inside the bounds it is checked against
TRACKING_RETRY_ROOM = 2e-3  # relative: and a retry, scaled by the room its predecessor's peaks left, this far
MIN_TRACKED_SPEED = 0.5  # a tracked axis' trajectory keeps at least this fraction of its speed over the ramp
RESTING_RAMP = (1e3, 1e6)  # 1/s, 1/s^2: the ramp when nothing moves (it is over within ~0.1 ms)


class ClockRamp:
    """The trajectory clock from (tau0, kappa0, kappa_dot0) at start to standstill: tau - tau0 follows phases of
    constant kappa_ddot; before start the clock runs at rate 1."""

    def __init__(self, start: float, tau0: float, phases: JerkPhases):
        self.start, self.tau0, self._phases = start, tau0, phases

    @property
    def duration(self) -> float:
        """s from the start to standstill."""
        return self._phases.duration

    @property
    def end_time(self) -> float:
        return self.start + self.duration

    @property
    def standstill(self) -> float:
        """The trajectory clock value (s) at which the axes stand still."""
        return self.tau0 + float(self._advance(np.array([self.duration]))[0][0])

    @property
    def phase_starts(self) -> np.ndarray:
        """s from the start at which kappa_ddot jumps."""
        return self._phases.starts

    def _advance(self, elapsed: np.ndarray):
        """(tau - tau0, kappa, kappa_dot, kappa_ddot) at elapsed s from the start."""
        return self._phases.evaluate(elapsed)

    def clock(self, t):
        """(tau, kappa, kappa_dot, kappa_ddot) at t (scalar or array, s)."""
        t = np.asarray(t, dtype=float)
        if t.size and t.max() < self.start:  # all before the ramp: the plain clock (what the general case gives)
            return t.copy(), np.ones_like(t), np.zeros_like(t), np.zeros_like(t)
        advance, rate, rate_change, rate_jerk = self._advance(t - self.start)
        before = t < self.start
        tau = np.where(before, t, self.tau0 + advance)
        return tau, np.where(before, 1.0, rate), np.where(before, 0.0, rate_change), np.where(before, 0.0, rate_jerk)


class StopRamp(ClockRamp):
    """The common ramp, kappa from 1 to 0 from start: the clock on which a virtual axis stops as fast as it can,
    within |p_ddot| <= deceleration (1/s) and |p_dddot| <= jerk (1/s^2). Its trajectory p(u) = u + c u^2 / 2 (u = tau -
    start) has speed 1 at the start and is accelerated by the trajectory itself at c = trajectory_acceleration (1/s).
    With c = q''/q' of the axis whose own stop is the longest and its e-stop limits over its speed, that axis makes
    exactly its own shortest stop (where its trajectory's acceleration is constant over the ramp); c = 0 is the
    symmetric ramp kappa_ddot -jerk, 0, +jerk. ValueError when the trajectory would come to rest (1 + c u = 0)
    before the standstill, or the virtual axis cannot stop without moving back (c^2 > 2 jerk)."""

    def __init__(self, start: float, deceleration: float, jerk: float, trajectory_acceleration: float = 0.0):
        self.deceleration, self.jerk, self.trajectory_acceleration = deceleration, jerk, trajectory_acceleration
        super().__init__(start, start, velocity_stop((1.0, trajectory_acceleration), (deceleration, jerk)))
        self.rest_margin = 1.0 + 2.0 * trajectory_acceleration * float(self._phases.states[-1, 0])
        moves_back = trajectory_acceleration != 0.0 and lowest_velocity(self._phases) < -RESTING_SPEED
        if self.rest_margin <= 0.0 or moves_back:  # (c = 0: jerk -J, 0, +J never moves back)
            raise ValueError(
                f"a stop ramp with trajectory acceleration {trajectory_acceleration} 1/s, deceleration "
                f"{deceleration} 1/s and jerk {jerk} 1/s^2 ends after its trajectory comes to rest, or moves back"
            )

    @property
    def shape(self) -> tuple[float, float, float]:
        """(deceleration, jerk, trajectory_acceleration): with the start, what PathStop and the drives carry."""
        return self.deceleration, self.jerk, self.trajectory_acceleration

    @cached_property
    def peak_rates(self) -> tuple[float, float]:
        """(peak |kappa_dot| 1/s, peak |kappa_ddot| 1/s^2) over the ramp."""
        grid = np.union1d(np.linspace(0.0, self.duration, DESIGN_SAMPLES + 1), self.phase_starts)
        _, _, rate_change, rate_jerk = self._advance(np.union1d(grid, grid[1:] - BOUNDARY_SIDE))
        return float(np.abs(rate_change).max()), float(np.abs(rate_jerk).max())

    def _advance(self, elapsed: np.ndarray):
        """The virtual axis' stop p(t) mapped to the clock: u = 2 p / (1 + r), kappa = p_dot / r with
        r = sqrt(1 + 2 c p), and its derivatives."""
        position, velocity, acceleration, jerk = self._phases.evaluate(elapsed)
        c = self.trajectory_acceleration
        if c == 0.0:
            return position, velocity, acceleration, jerk
        r = np.sqrt(np.maximum(1.0 + 2.0 * c * position, min(1.0, self.rest_margin)))  # rounding only
        return (
            2.0 * position / (1.0 + r),
            velocity / r,
            acceleration / r - c * velocity**2 / r**3,
            jerk / r - 3.0 * c * acceleration * velocity / r**3 + 3.0 * c**2 * velocity**3 / r**5,
        )


def velocity_stop(state: tuple[float, float], limits: tuple[float, float]) -> JerkPhases:
    """The shortest jerk-limited stop from (velocity, acceleration) > 0 to rest within limits (|acceleration|,
    |jerk|), as phases of constant jerk from position 0 (ruckig's velocity interface)."""
    velocity, acceleration = state
    if acceleration == 0.0 and velocity > 0.0:  # the closed form: jerk -J, 0, +J (an authority's ramp, each step)
        deceleration, jerk = limits
        jerk_time = min(deceleration / jerk, math.sqrt(velocity / jerk))
        constant_time = max(0.0, (velocity - jerk * jerk_time**2) / (jerk * jerk_time))
        durations = np.array([jerk_time, constant_time, jerk_time])
        return JerkPhases((0.0, velocity, 0.0), durations, np.array([-jerk, 0.0, jerk]))
    parameters = ruckig.InputParameter(1)
    parameters.control_interface = ruckig.ControlInterface.Velocity
    parameters.current_position, parameters.current_velocity = [0.0], [state[0]]
    parameters.current_acceleration = [state[1]]
    parameters.target_velocity, parameters.target_acceleration = [0.0], [0.0]
    parameters.max_velocity = [abs(state[0]) + 1.0]
    parameters.max_acceleration, parameters.max_jerk = [limits[0]], [limits[1]]
    return ruckig_phases(parameters)


def ruckig_phases(parameters: ruckig.InputParameter) -> JerkPhases:
    """The one-axis ruckig profile for parameters (its brake phases first, if any) as phases of constant jerk from
    the current state, position relative to it."""
    trajectory = ruckig.Trajectory(1)
    ruckig.Ruckig(1).calculate(parameters, trajectory)
    profile = trajectory.profiles[0][0]
    durations, jerks = list(profile.t), list(profile.j)
    if profile.brake.duration > 0.0:
        durations, jerks = list(profile.brake.t) + durations, list(profile.brake.j) + jerks
    initial = (0.0, parameters.current_velocity[0], parameters.current_acceleration[0])
    return JerkPhases(initial, np.array(durations), np.array(jerks))


def lowest_velocity(phases: JerkPhases) -> float:
    """The lowest velocity of phases: at a phase boundary, or inside a phase where its acceleration crosses 0."""
    velocities, accelerations = phases.states[:-1, 1], phases.states[:-1, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        crossing = -accelerations / phases.jerks
        inside = (crossing > 0.0) & (crossing < phases.durations)
        turning = velocities - accelerations**2 / (2.0 * phases.jerks)
    return float(min(phases.states[:, 1].min(), turning[inside].min(initial=math.inf)))


def ruckig_ramp(t0: float, state: tuple[float, float, float], tau_end: float, limits: tuple[float, float]):
    """The time-optimal ClockRamp from the clock state at t0 to standstill at tau_end, never backwards, within
    limits (|kappa_dot|, |kappa_ddot|) (ruckig, one degree of freedom, positions relative to tau0); RuckigError
    when tau_end cannot be reached so."""
    tau0, kappa0, kappa_dot0 = state
    parameters = ruckig.InputParameter(1)
    parameters.current_position, parameters.current_velocity = [0.0], [kappa0]
    parameters.current_acceleration = [kappa_dot0]
    parameters.target_position, parameters.target_velocity, parameters.target_acceleration = (
        [tau_end - tau0],
        [0.0],
        [0.0],
    )
    parameters.max_velocity = [max(kappa0, 1.0)]
    parameters.max_acceleration, parameters.max_jerk = [limits[0]], [limits[1]]
    phases = ruckig_phases(parameters)
    if lowest_velocity(phases) < -RESTING_SPEED:
        raise ruckig.RuckigError("the standstill is reachable with these limits only by moving back along the path")
    return ClockRamp(t0, tau0, phases)


def join_ramp(t0: float, state: tuple[float, float, float], ramp: StopRamp) -> ClockRamp:
    """A driver that is late for ramp (or on another ramp) joins it from its clock state at t0 and stands still
    where it does: the gentlest such ramp, its limits scaled up from ramp's until the standstill is reachable
    (a late driver must brake harder to stop at the same point; DESIGN_MARGIN absorbs a few ms of lateness)."""
    tau_end = max(ramp.standstill, state[0])
    rates = ramp.peak_rates

    def attempt(index: int) -> ClockRamp | None:
        scale = JOIN_SCALES[index]
        try:
            return ruckig_ramp(t0, state, tau_end, (rates[0] * scale, rates[1] * scale))
        except ruckig.RuckigError:
            return None

    # the gentlest reachable scale, by bisection: a standstill reachable with some limits is reachable with larger
    # ones (a linear scan cost up to 240 ruckig calls, ~25 ms per hopeless join, in every drive and driver at once)
    low, high = 0, len(JOIN_SCALES) - 1
    best = attempt(high)
    if best is None:
        return StopRamp(t0, *RESTING_RAMP)
    while low < high:
        middle = (low + high) // 2
        found = attempt(middle)
        if found is None:
            low = middle + 1
        else:
            best, high = found, middle
    return best  # the attempt at index high == low


FIELDS = ("positions", "velocities", "accelerations")
# sample(tau (n,)) -> (velocity, acceleration, jerk), each (n, k): the trajectories of every known axis
TrajectorySampler = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


def trajectory_sampler(trajectories: list) -> TrajectorySampler:
    """The TrajectorySampler of joint_trajectory.JointTrajectory objects (their axes side by side); one batched
    interpolation when they share their point times (the planner's four trajectories do)."""
    first = trajectories[0]
    if all(np.array_equal(t.times, first.times) and t.start_time == first.start_time for t in trajectories):
        times, start = first.times, first.start_time
        spline = QuinticSpline(
            times, *(np.concatenate([getattr(t, name) for t in trajectories], axis=1) for name in FIELDS)
        )

        def sample(clock: np.ndarray):
            return spline.sample(clock - start)[1:]

        return sample

    def sample_each(clock: np.ndarray):
        states = [t.kinematics(clock) for t in trajectories]
        return tuple(np.concatenate([state[k] for state in states], axis=1) for k in (1, 2, 3))

    return sample_each


def ramp_peaks(ramp: StopRamp, sample: TrajectorySampler, rate: float = DESIGN_RATE) -> tuple[np.ndarray, np.ndarray]:
    """(k,) peak |a| and |jerk| of every axis over the ramp, from the trajectories' own v, a, jerk."""
    grid = np.linspace(0.0, ramp.duration, max(DESIGN_SAMPLES, int(np.ceil(ramp.duration * rate))) + 1)
    boundaries = np.concatenate([ramp.phase_starts - BOUNDARY_SIDE, ramp.phase_starts + BOUNDARY_SIDE])
    t = ramp.start + np.union1d(grid, np.clip(boundaries, 0.0, ramp.duration))  # both sides of every jump
    tau, kappa, kappa_dot, kappa_ddot = ramp.clock(t)
    velocity, acceleration, jerk = sample(tau)
    k, kd, kdd = kappa[:, None], kappa_dot[:, None], kappa_ddot[:, None]
    axis_acceleration = acceleration * k**2 + velocity * kd
    axis_jerk = jerk * k**3 + 3.0 * acceleration * k * kd + velocity * kdd
    return np.abs(axis_acceleration).max(axis=0), np.abs(axis_jerk).max(axis=0)


def design_stop(
    start: float, sample: TrajectorySampler, a_stop: np.ndarray, j_stop: np.ndarray, tightening: int = 0
) -> StopRamp:
    """The shortest StopRamp from start whose every axis stays within (1 - DESIGN_MARGIN) a_stop and j_stop (k,),
    in a bounded number of evaluations (it runs in a control loop that shares a core with its peers): at constant
    speed the bounds a_stop / |v| and j_stop / |v| of the fastest axis; where the trajectories accelerate, lowered
    by their own peak accelerations and jerks over the window the ramp spans (conservative by up to ~2 x in
    duration while the trajectory brakes); checked on the ramp, and scaled down if the check fails. Then up to
    tightening checked steps raise deceleration and jerk towards the limits the checked peaks leave (a fault's
    stop takes them; an authority's ramp, redesigned every step, keeps the one-pass design)."""
    speed = np.abs(sample(np.array([start]))[0][0])
    moving = speed > RESTING_SPEED
    if not moving.any():
        return StopRamp(start, *RESTING_RAMP)
    deceleration = float(np.min(a_stop[moving] / speed[moving]))
    jerk = float(np.min(j_stop[moving] / speed[moving]))
    a_bound, j_bound = a_stop * (1.0 - DESIGN_MARGIN), j_stop * (1.0 - DESIGN_MARGIN)
    ramp = StopRamp(start, deceleration * (1.0 - DESIGN_MARGIN), jerk * (1.0 - DESIGN_MARGIN))
    for _ in range(DESIGN_PASSES):
        window = 2.0 * ramp.duration
        velocity, acceleration, own_jerk = (
            np.abs(x).max(axis=0) for x in sample(start + np.linspace(0.0, window, DESIGN_SAMPLES + 1))
        )
        moving = velocity > RESTING_SPEED
        bounded_a = float(np.min((a_bound - acceleration)[moving] / velocity[moving]))
        # the cross term 3 q'' kappa kappa_dot takes at most half of what the jerk bound leaves
        with np.errstate(divide="ignore"):
            bounded_a = min(bounded_a, float(np.min(0.5 * (j_bound - own_jerk) / (3.0 * acceleration))))
        bounded_a = max(bounded_a, RESTING_SPEED)  # an e-stop limit no above the motion limit stops very slowly
        bounded_j = float(np.min((j_bound - own_jerk - 3.0 * acceleration * bounded_a)[moving] / velocity[moving]))
        ramp = StopRamp(start, min(bounded_a, ramp.deceleration), min(bounded_j, ramp.jerk))
        if ramp.duration <= window:
            break
    for _ in range(DESIGN_PASSES):
        peak_a, peak_j = ramp_peaks(ramp, sample)
        if np.all(peak_a <= a_bound) and np.all(peak_j <= j_bound):
            break
        ramp = StopRamp(start, ramp.deceleration * 0.8, ramp.jerk * 0.8)
    else:
        return ramp
    if tightening > 0:
        tracking = tracking_stop(start, sample, a_bound * (1.0 - TRACKING_ROOM), j_bound * (1.0 - TRACKING_ROOM))
        for _ in range(DESIGN_PASSES if tracking is not None else 0):
            if tracking.duration >= ramp.duration:
                break
            tracking_peaks = ramp_peaks(tracking, sample)
            with np.errstate(divide="ignore"):
                room = np.array([np.min(a_bound / tracking_peaks[0]), np.min(j_bound / tracking_peaks[1])])
            if np.all(room >= 1.0):
                ramp, peak_a, peak_j = tracking, *tracking_peaks
                break
            # another axis, or the tracked one where its trajectory's acceleration changes, leaves the limits
            shape = np.array(tracking.shape[:2]) * np.minimum(room, 1.0) * (1.0 - TRACKING_RETRY_ROOM)
            tracking = StopRamp(start, *shape, tracking.trajectory_acceleration)
    return tighten_stop(ramp, (peak_a, peak_j), sample, a_bound, j_bound, tightening)


def tracking_stop(start: float, sample: TrajectorySampler, a_bound: np.ndarray, j_bound: np.ndarray):
    """The StopRamp on which the axis whose own stop within a_bound and j_bound (k,) is the longest makes exactly
    that stop (where its trajectory's acceleration is constant over the ramp): no path-consistent stop is shorter.
    None when its trajectory would come to rest (its speed falling to under MIN_TRACKED_SPEED of the start's)
    before the standstill; the other axes are not checked here."""
    velocity, acceleration = (x[0] for x in sample(np.array([start]))[:2])
    own = [
        minimum_stop_time(v, a, sa, sj) if abs(v) > RESTING_SPEED else 0.0
        for v, a, sa, sj in zip(velocity, acceleration, a_bound, j_bound, strict=True)
    ]
    limiting = int(np.argmax(own))
    speed = abs(float(velocity[limiting]))
    if speed <= RESTING_SPEED:
        return None
    c = float(acceleration[limiting] / velocity[limiting])
    try:
        ramp = StopRamp(start, float(a_bound[limiting]) / speed, float(j_bound[limiting]) / speed, c)
    except ValueError:
        return None
    return ramp if ramp.rest_margin >= MIN_TRACKED_SPEED**2 else None


def tighten_stop(
    ramp: StopRamp,
    peaks: tuple[np.ndarray, np.ndarray],
    sample: TrajectorySampler,
    a_bound: np.ndarray,
    j_bound: np.ndarray,
    steps: int,
) -> StopRamp:
    """A shorter ramp than ramp (checked within a_bound and j_bound, its peaks given) in at most steps checks: the
    deceleration and jerk scaled by the room the peaks leave; a step that fails the check is halved (in log)."""
    factor = None  # the growth of (deceleration, jerk) to check next
    for _ in range(steps):
        if factor is None:
            with np.errstate(divide="ignore"):
                room = np.array([np.min(a_bound / peaks[0]), np.min(j_bound / peaks[1])])
            factor = np.minimum(room, TIGHTEN_GROWTH)
            if np.all(factor <= 1.0 + TIGHTEN_TOLERANCE):
                break
        candidate = StopRamp(
            ramp.start, ramp.deceleration * factor[0], ramp.jerk * factor[1], ramp.trajectory_acceleration
        )
        candidate_peaks = ramp_peaks(candidate, sample)
        if np.all(candidate_peaks[0] <= a_bound) and np.all(candidate_peaks[1] <= j_bound):
            ramp, peaks, factor = candidate, candidate_peaks, None
        else:
            factor = np.sqrt(factor)
    return ramp


def minimum_stop_time(velocity: float, acceleration: float, a_stop: float, j_stop: float) -> float:
    """s: the shortest jerk-limited stop of one axis from (velocity, acceleration) within a_stop and j_stop (a lower
    bound for any stop of a path that contains this axis)."""
    return velocity_stop((velocity, float(np.clip(acceleration, -a_stop, a_stop))), (a_stop, j_stop)).duration


@dataclass(frozen=True)
class StopCommand:
    """A PathStop as heard: the common ramp, who asked and why. A request (no ramp) asks the drivers to design one."""

    ramp: StopRamp | None
    origin: str
    reason: str


class StoppingClock:
    """One driver's (or drive's) trajectory clock: real time up to its movement authority's ramp
    (merging_core.movement_authority), which extend() moves later while all is well; once it adopts a stop, the
    ramp to the earliest standstill of all the stops it has heard (joining it from its own state when the ramp has
    already begun). Without authority and without a stop, real time."""

    def __init__(self):
        self.command: StopCommand | None = None
        self.ramp: ClockRamp | None = None

    def extend(self, authority: StopRamp, now: float, motion_start: float = -math.inf) -> bool:
        """Take authority, a ramp that starts no earlier than the current one, as the new end of the authority;
        refused once a stop is adopted or the current authority's ramp has begun at now (the drive finishes it).
        Before motion_start (s, the trajectory's start, before which its reference holds still) the clock may be
        anywhere before it without moving an axis, so an authority that ran out there is renewed."""
        if self.command is not None:
            return False
        renewable = now <= motion_start and authority.start >= now
        if not renewable and self.ramp is not None and (now > self.ramp.start or authority.start < self.ramp.start):
            return False
        self.ramp = authority
        return True

    def began(self, now: float) -> bool:
        """True when the clock's ramp (authority or stop) has begun at now."""
        return self.ramp is not None and now > self.ramp.start

    def state(self, t: float) -> tuple[float, float, float]:
        """(tau, kappa, kappa_dot) at t."""
        if self.ramp is None:
            return t, 1.0, 0.0
        tau, kappa, kappa_dot, *_ = self.ramp.clock(t)
        return float(tau), float(kappa), float(kappa_dot)

    def adopt(self, command: StopCommand, now: float) -> bool:
        """Follow command if its standstill is earlier than the current one's; True when adopted. now: the time of
        the next reference this driver computes (its previous one was on the current clock)."""
        if self.command is not None and command.ramp.standstill >= self.command.ramp.standstill - SAME_STANDSTILL:
            return False
        if now <= command.ramp.start and not self.began(now):
            self.ramp = command.ramp
        else:
            self.ramp = join_ramp(now, self.state(now), command.ramp)
        self.command = command
        return True

    def stopped(self, t: float) -> bool:
        return self.ramp is not None and t >= self.ramp.end_time


def ramp_start_ns(detection_ns: int, lead: float = STOP_LEAD) -> int:
    """The common-clock instant (ns) at which a stop detected at detection_ns begins: lead (s) later, on the grid.
    STOP_LEAD when the axes may have left the path; longer when they still follow it (a drive's controlled-stop
    fault), so that every peer hears the stop before it begins."""
    earliest = detection_ns + round(lead * 1e9)
    return -(-earliest // STOP_GRID_NS) * STOP_GRID_NS
