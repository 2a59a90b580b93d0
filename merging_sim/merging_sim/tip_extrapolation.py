"""Where the positioner tips are now, from their drivers' last reports, ROS-free (m, m/s, m/s^2, s, world frame).

Between reports a tip moves on with its reported velocity and acceleration. A drive that hears nothing from its
driver for longer than its communication watchdog stops by itself on its quick-stop ramp, its velocity falling
linearly to zero over the ramp time, as fieldbus servo drives do when they lose their controller. The cell sets
the watchdog to the drivers' heartbeat timeout and the ramp to their coordinated-stop duration, so the axes of a
dead driver stop on the same schedule as the coordinated stop of all the others.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DriveWatchdog:
    timeout: float = 0.05  # s without a report before the drive stops by itself
    quick_stop: float = 0.05  # s of the drive's own ramp from its last velocity to standstill


def extrapolate_tips(
    watchdog: DriveWatchdog,
    position: np.ndarray,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    age: np.ndarray,
    silence: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) tip positions and velocities now, from each tip's last report (n, 3) of position, velocity and
    acceleration. age (n,) s is the wall time since the report: a drive moves on during a pause of the simulating
    machine. silence (n,) s is that time counted on the simulation's running time, which decides the watchdog."""
    overdue = np.maximum(silence - watchdog.timeout, 0.0)
    coast = (age - overdue)[:, None]  # the drive moved on until its watchdog fired
    position = position + velocity * coast + acceleration * coast**2 / 2
    velocity = velocity + acceleration * coast
    ramp = np.minimum(overdue, watchdog.quick_stop)[:, None]
    position = position + velocity * ramp - velocity * ramp**2 / (2 * watchdog.quick_stop)
    return position, velocity * (1.0 - ramp / watchdog.quick_stop)
