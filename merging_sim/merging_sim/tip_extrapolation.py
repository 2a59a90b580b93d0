"""Where the positioner tips are now, from their drivers' last reports, ROS-free (m, m/s, m/s^2, s, world frame).

Between reports a tip moves on with its reported velocity and acceleration. A drive that hears nothing from its
driver for longer than its communication watchdog goes on by itself, as an interpolating drive with its
trajectory buffered does: it follows its positioner's trajectory on its own clock and obeys the coordinated stops
broadcast on the path-stop topic (the earliest standstill of all it has heard), so the axes of a dead driver and
the live ones stand still at one point of the path. A drive with no trajectory makes its own quick stop (CiA 402
quick-stop deceleration, here each axis' a_stop) from where its watchdog fired, and holds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from merging_core.joint_trajectory import JointTrajectory
from merging_core.path_stop import StopCommand, StoppingClock


@dataclass(frozen=True)
class DriveWatchdog:
    timeout: float  # s without a report before the drive goes on by itself (the cell's heartbeat timeout)


class DriveFollower:
    """One positioner's drives on their own: the trajectory it was given and the stops it has heard."""

    def __init__(self):
        self.trajectory: JointTrajectory | None = None
        self.clock = StoppingClock()

    def follow(self, trajectory: JointTrajectory) -> None:
        self.trajectory, self.clock = trajectory, StoppingClock()

    def hear(self, command: StopCommand, now: float) -> None:
        if self.trajectory is not None and command.ramp is not None:
            self.clock.adopt(command, now)

    def reference(self, now: float) -> tuple[np.ndarray, np.ndarray] | None:
        """(3,) axis positions m and velocities m/s at now, or None without a trajectory."""
        if self.trajectory is None:
            return None
        tau, rate, _ = self.clock.state(now)
        state = self.trajectory.sample(tau)
        return state.position, state.velocity * rate


class SimulatedDrives:
    """The drives of n tips, each axis with its quick-stop deceleration (n, 3) m/s^2; remembers where each drive's
    watchdog fired, from where a drive without a trajectory makes its quick stop."""

    def __init__(self, watchdog: DriveWatchdog, quick_stop: np.ndarray):
        self.watchdog = watchdog
        self.quick_stop = np.asarray(quick_stop, dtype=float)
        count = len(self.quick_stop)
        self.followers = [DriveFollower() for _ in range(count)]
        # per drive: (report stamp, tip position m, tip velocity m/s) when its watchdog fired
        self.fired: list[tuple[float, np.ndarray, np.ndarray] | None] = [None] * count

    def tips(
        self,
        stamps: np.ndarray,
        position: np.ndarray,
        velocity: np.ndarray,
        acceleration: np.ndarray,
        age: np.ndarray,
        silence: np.ndarray,
        now: float,
        bases: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """(n, 3) tip positions and velocities now, from each tip's last report (stamps (n,) s; position, velocity,
        acceleration (n, 3)). age (n,) s is the wall time since the report: a drive moves on during a pause of the
        simulating machine. silence (n,) s is that time counted on the simulation's running time, which decides
        the watchdog. now: s on the common clock; bases (n, 3) m: tip position at axis coordinates 0."""
        watchdog = self.watchdog
        coast = (age - np.maximum(silence - watchdog.timeout, 0.0))[:, None]  # wall time until the watchdog fired
        tips = position + velocity * coast + acceleration * coast**2 / 2
        tip_velocities = velocity + acceleration * coast
        for i, stamp in enumerate(stamps):
            if silence[i] <= watchdog.timeout:
                self.fired[i] = None
                continue
            if self.fired[i] is None or self.fired[i][0] != stamp:
                self.fired[i] = (stamp, tips[i].copy(), tip_velocities[i].copy())
            own = self.followers[i].reference(now)
            if own is None:
                _, fired_position, fired_velocity = self.fired[i]
                braking = np.minimum(silence[i] - watchdog.timeout, np.abs(fired_velocity) / self.quick_stop[i])
                deceleration = -np.sign(fired_velocity) * self.quick_stop[i]
                tips[i] = fired_position + fired_velocity * braking + deceleration * braking**2 / 2
                tip_velocities[i] = fired_velocity + deceleration * braking
            else:
                tips[i], tip_velocities[i] = bases[i] + own[0], own[1]
        return tips, tip_velocities
