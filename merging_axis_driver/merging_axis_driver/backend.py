"""Axis backends: where the driver's setpoints go and where the measured state comes from (SI units).

AxisBackend is the interface; SimServoBackend is a simulated servo; a fieldbus backend will implement the same.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from merging_core.joint_trajectory import AxisState


class AxisBackend(Protocol):
    def write(self, setpoint: AxisState, period: float) -> None:
        """Send the position/velocity/acceleration setpoint of now; period (s) is the time since the last write."""

    def read(self) -> AxisState:
        """The measured state of the three axes."""

    def inject(self, kind: str, axis: int, lag_factor: float) -> None:
        """Simulation only (the driver's fault parameter, faults.py): make an axis 'stall' or 'lag'. A hardware
        backend raises NotImplementedError."""


class SimServoBackend:
    """Three axes, each a position loop with velocity feed-forward: x_ddot = w^2 (x_ref - x) + 2 z w (v_ref - x_dot).

    Without acceleration feed-forward the following error settles at a_ref / w^2 (1 um at 10 mm/s^2 and the driver's
    default bandwidth w = 100 rad/s), like a real drive. The servo advances over the period that ends at the setpoint's time, in small sub-steps, so read() is the
    state at that time.
    """

    def __init__(self, initial_position: np.ndarray, bandwidth: float, damping: float = 1.0, max_step: float = 1e-3):
        self.position = np.array(initial_position, dtype=float)
        self.velocity = np.zeros(3)
        self.acceleration = np.zeros(3)
        self.bandwidth = np.full(3, bandwidth)
        self.damping = damping
        self.stalled = np.zeros(3, dtype=bool)
        self.feedforward = np.ones(3)
        self.max_step = max_step

    def write(self, setpoint: AxisState, period: float) -> None:
        steps = max(1, int(np.ceil(period / self.max_step)))
        h = period / steps
        w, z = self.bandwidth, self.damping
        for k in range(steps):
            reference = setpoint.position + setpoint.velocity * (k * h - period)  # at the sub-step start
            self.acceleration = w * w * (reference - self.position) + 2.0 * z * w * (
                self.feedforward * setpoint.velocity - self.velocity
            )
            self.acceleration[self.stalled] = 0.0
            self.velocity = np.where(self.stalled, 0.0, self.velocity + self.acceleration * h)
            self.position = self.position + self.velocity * h

    def read(self) -> AxisState:
        return AxisState(self.position.copy(), self.velocity.copy(), self.acceleration.copy())

    def inject(self, kind: str, axis: int, lag_factor: float) -> None:
        """Simulated faults: 'stall' jams the axis where it is; 'lag' divides its bandwidth by lag_factor and drops
        its velocity feed-forward, so that its following error grows to about 2 v / bandwidth."""
        if kind == "stall":
            self.stalled[axis] = True
        else:
            self.bandwidth[axis] /= lag_factor
            self.feedforward[axis] = 0.0
