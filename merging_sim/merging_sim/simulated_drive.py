"""The simulated drives' position loops, ROS-free, SI units, times in s of the common clock (axis coordinates).

A drive executes its buffered trajectory under authority (merging_core.authority_trajectory). Each axis is a
position loop (ServoLoops) with velocity feed-forward,
x_ddot = w^2 (x_ref - x) + 2 z w (v_ref - x_dot): its following error settles at a_ref / w^2 (1 um at 10 mm/s^2
and w = 100 rad/s), like a real drive's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
