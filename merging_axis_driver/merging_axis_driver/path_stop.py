"""Path-consistent stop: every driver slows its trajectory clock with the same smooth time scaling from the same
start instant, so all 12 axes decelerate along the planned rigid-body path and stop together. ROS-free, SI units.

kappa(u) = 1 - 3u^2 + 2u^3 (u = (t - start) / duration) is the clock rate; the clock advances by duration / 2
during the stop and the axes stand still at start + duration.
"""

from __future__ import annotations

from dataclasses import dataclass

from .joint_trajectory import AxisState, JointTrajectory


@dataclass(frozen=True)
class PathStop:
    """start: s on the drivers' common clock; duration: s from full speed to standstill."""

    start: float
    duration: float
    reason: str = ""

    def clock(self, t: float) -> tuple[float, float, float]:
        """(trajectory time s, clock rate, clock acceleration 1/s) at time t."""
        u = min(max((t - self.start) / self.duration, 0.0), 1.0)
        elapsed = self.duration * (u - u**3 + u**4 / 2.0) if t > self.start else t - self.start
        rate = 1.0 - 3.0 * u**2 + 2.0 * u**3 if t > self.start else 1.0
        rate_change = -(6.0 * u - 6.0 * u**2) / self.duration if 0.0 < u < 1.0 else 0.0
        return self.start + elapsed, rate, rate_change

    def stopped(self, t: float) -> bool:
        return t >= self.start + self.duration

    def sample(self, trajectory: JointTrajectory, t: float) -> AxisState:
        """The trajectory's state on the slowed clock: v = v_traj kappa, a = a_traj kappa^2 + v_traj kappa_dot."""
        clock, rate, rate_change = self.clock(t)
        state = trajectory.sample(clock)
        return AxisState(
            state.position,
            state.velocity * rate,
            state.acceleration * rate**2 + state.velocity * rate_change,
        )
