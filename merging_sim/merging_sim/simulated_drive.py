"""One positioner's three simulated drives, ROS-free, SI units, times in s of the common clock (axis coordinates).

A drive executes its buffered trajectory on its own clock under the movement authority its driver grants
(merging_core.movement_authority): the path clock runs at rate 1 up to the authority's ramp and then slows to
standstill; a coordinated stop replaces the authority with the stop's ramp. Without authority for its trajectory
the drive holds where it is. Each axis is a position loop (ServoLoops) with velocity feed-forward,
x_ddot = w^2 (x_ref - x) + 2 z w (v_ref - x_dot): its following error settles at a_ref / w^2 (1 um at 10 mm/s^2
and w = 100 rad/s), like a real drive's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from merging_core.joint_trajectory import JointTrajectory
from merging_core.movement_authority import SAME_TRAJECTORY, AuthorityGrant
from merging_core.path_stop import StopCommand, StoppingClock

LAG_FACTOR = 20.0  # a lagging axis' bandwidth is divided by this, and it loses its velocity feed-forward


@dataclass(frozen=True)
class ServoSamples:
    """(n, k) per axis at the sub-step ends: actual position m, velocity m/s, acceleration m/s^2."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


class ServoLoops:
    """The position loops of k axes (bandwidth rad/s, damping ratio), advanced together."""

    def __init__(self, initial_position: np.ndarray, bandwidth: float, damping: float = 1.0):
        self.position = np.array(initial_position, dtype=float)
        count = len(self.position)
        self.velocity = np.zeros(count)
        self.bandwidth = np.full(count, float(bandwidth))
        self.damping = damping
        self.feedforward = np.ones(count)
        self.stalled = np.zeros(count, dtype=bool)

    def inject(self, kind: str, axis: int) -> None:
        """Simulated faults: 'stall' jams the axis where it is; 'lag' divides its bandwidth by LAG_FACTOR and drops
        its velocity feed-forward, so that its following error grows to about 2 v / bandwidth."""
        if kind == "stall":
            self.stalled[axis] = True
        else:
            self.bandwidth[axis] /= LAG_FACTOR
            self.feedforward[axis] = 0.0

    def advance(self, demand_position: np.ndarray, demand_velocity: np.ndarray, step: float) -> ServoSamples:
        """Follow the demand (n, k) m and m/s over n sub-steps of step s, each demand at its sub-step's start
        (semi-implicit Euler, stable for bandwidth x step << 1); the samples are at the sub-steps' ends."""
        count = len(demand_position)
        position, velocity, acceleration = (np.empty_like(demand_position) for _ in range(3))
        gain, damping = self.bandwidth**2, 2.0 * self.damping * self.bandwidth
        moving = ~self.stalled
        for k in range(count):
            commanded = moving * (
                gain * (demand_position[k] - self.position)
                + damping * (self.feedforward * demand_velocity[k] - self.velocity)
            )
            self.velocity = moving * (self.velocity + commanded * step)
            self.position = self.position + self.velocity * step
            position[k], velocity[k], acceleration[k] = self.position, self.velocity, commanded
        return ServoSamples(position, velocity, acceleration)


class SimulatedDrive:
    """The trajectory generator of k axes (a positioner's three, or one CiA 402 drive's one): its buffered trajectory
    on a clock under authority."""

    def __init__(self, initial_position: np.ndarray):
        self.hold = np.array(initial_position, dtype=float)  # m: where the drive holds without authority
        self.trajectory: JointTrajectory | None = None
        self.clock = StoppingClock()
        self.refused: str | None = None  # why the last grant was refused, for the drive's log

    def load(self, trajectory: JointTrajectory) -> None:
        """Buffer a trajectory; it moves only once authority for it is granted."""
        self.trajectory, self.clock, self.refused = trajectory, StoppingClock(), None

    def grant(self, grant: AuthorityGrant, now: float) -> None:
        """Follow a driver's grant heard at now (s): extend the authority, or adopt a stop."""
        trajectory = self.trajectory
        if trajectory is None or abs(grant.trajectory_start - trajectory.start_time) > SAME_TRAJECTORY:
            self.refused = "a grant for a trajectory this drive does not hold"
            return
        if self.clock.ramp is None and now > trajectory.start_time:
            # it never moved: a stop changes nothing, an authority would start it alone off its peers' path
            self.refused = (
                f"first {'stop' if grant.stopping else 'authority'} heard after the trajectory's start: holding"
            )
        elif grant.stopping:
            self.clock.adopt(StopCommand(grant.ramp, grant.origin, grant.reason), now)
        elif not self.clock.extend(grant.ramp, now, trajectory.start_time):
            self.refused = "authority extended after its ramp began: finishing it"

    def demand(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(n, k) reference position m, velocity m/s, acceleration m/s^2 at times (n,) s: the trajectory on the
        clock; where it was last without authority."""
        count, axes = len(times), len(self.hold)
        if self.trajectory is None or self.clock.ramp is None:
            return np.tile(self.hold, (count, 1)), np.zeros((count, axes)), np.zeros((count, axes))
        trajectory = self.trajectory
        tau, rate, rate_change, _ = self.clock.ramp.clock(times)
        position, velocity, acceleration, _ = trajectory.kinematics(tau)
        if tau[0] - trajectory.start_time < trajectory.times[0]:  # (the clock never runs back)
            before = tau - trajectory.start_time < trajectory.times[0]  # from the state at receipt (jtc semantics)
            for k in np.flatnonzero(before):
                state = trajectory.sample(float(tau[k]))
                position[k], velocity[k], acceleration[k] = state.position, state.velocity, state.acceleration
        rate, rate_change = rate[:, None], rate_change[:, None]
        self.hold = position[-1].copy()
        return position, velocity * rate, acceleration * rate**2 + velocity * rate_change
