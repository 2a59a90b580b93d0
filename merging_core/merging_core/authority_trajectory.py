"""The trajectory generator of a drive, ROS-free (SI units, axis coordinates, times in s of the common clock): its
buffered trajectory on its own clock under the movement authority its driver grants
(merging_core.movement_authority). The path clock runs at rate 1 up to the authority's ramp and then slows to
standstill; a coordinated stop replaces the authority with the stop's ramp; without authority for its trajectory it
holds where it is. The simulated drives execute it (merging_sim), and so does a cyclic (CSP) master for drives that
hold nothing ahead (merging_axis_driver.cyclic_master): the position it sends before each SYNC.
"""

from __future__ import annotations

import numpy as np

from .joint_trajectory import JointTrajectory
from .movement_authority import SAME_TRAJECTORY, AuthorityGrant
from .path_stop import StopCommand, StoppingClock


class AuthorityTrajectory:
    """The trajectory generator of k axes (a positioner's three, or one CiA 402 drive's one)."""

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
