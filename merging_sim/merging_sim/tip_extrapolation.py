"""Where the positioner tips are now, from their drivers' last reports, ROS-free (m, m/s, m/s^2, s, world frame).

Between reports a tip moves on with its reported velocity and acceleration. A drive that hears nothing from its
driver for longer than its communication watchdog stops by itself on its quick-stop ramp, its velocity falling
linearly to zero over the ramp time, then holds, as fieldbus servo drives do when they lose their controller. The
cell sets the watchdog to the drivers' heartbeat timeout and the ramp to their coordinated-stop duration, so the
axes of a dead driver stop on the same schedule as the coordinated stop of all the others.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DriveWatchdog:
    timeout: float = 0.05  # s without a report before the drive stops by itself
    quick_stop: float = 0.05  # s of the drive's own ramp from its last velocity to standstill


class SimulatedDrives:
    """The drives of n tips; remembers where each drive's watchdog fired, so that a stopped drive holds."""

    def __init__(self, watchdog: DriveWatchdog, count: int):
        self.watchdog = watchdog
        self.fired: list[tuple[float, np.ndarray, np.ndarray] | None] = [None] * count  # (report stamp, p, v)

    def tips(
        self,
        stamps: np.ndarray,
        position: np.ndarray,
        velocity: np.ndarray,
        acceleration: np.ndarray,
        age: np.ndarray,
        silence: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """(n, 3) tip positions and velocities now, from each tip's last report (stamps (n,) s; position, velocity,
        acceleration (n, 3)). age (n,) s is the wall time since the report: a drive moves on during a pause of the
        simulating machine. silence (n,) s is that time counted on the simulation's running time, which decides
        the watchdog."""
        watchdog = self.watchdog
        coast = (age - np.maximum(silence - watchdog.timeout, 0.0))[:, None]  # wall time until the watchdog fired
        tips = position + velocity * coast + acceleration * coast**2 / 2
        tip_velocities = velocity + acceleration * coast
        for i, stamp in enumerate(stamps):
            overdue = silence[i] - watchdog.timeout
            if overdue <= 0.0:
                self.fired[i] = None
                continue
            if self.fired[i] is None or self.fired[i][0] != stamp:
                self.fired[i] = (stamp, tips[i].copy(), tip_velocities[i].copy())
            _, fired_position, fired_velocity = self.fired[i]
            ramp = min(overdue, watchdog.quick_stop)
            tips[i] = fired_position + fired_velocity * (ramp - ramp**2 / (2 * watchdog.quick_stop))
            tip_velocities[i] = fired_velocity * (1.0 - ramp / watchdog.quick_stop)
        return tips, tip_velocities
