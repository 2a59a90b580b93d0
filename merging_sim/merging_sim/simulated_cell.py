"""The simulated cell, ROS-free: the 12 drives and the compliant part integrated together in one loop (SI units,
world frame, times in s of the common clock).

Sub-steps of one fixed length (SUB_STEP, or shorter for the stiffest mode of the part on its joints) on a grid of
the common clock: each first advances the drives, which execute their trajectories under authority, then the part
under the tips they reach. Tips and part therefore never disagree because of process scheduling, and the
discretisation is the same whenever the process runs (a step that varied with the loop's jitter would make the
servo's discrete following error, and so its acceleration, jump: ~0.02 m/s^2 at 10 mm/s). A pause of the
simulating process is caught up by stepping the whole cell through the gap.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from merging_core.authority_trajectory import AuthorityTrajectory
from merging_core.dynamics import slider_loads
from merging_core.kinematics import inverse_kinematics
from merging_core.pose import Pose
from merging_core.system_model import SystemModel

from .part_dynamics import CompliantPart
from .simulated_drive import ServoLoops, ServoSamples

SUB_STEP = 1e-3  # s, the longest integration step (bandwidth 100 rad/s x 1 ms = 0.1 rad)


@dataclass(frozen=True)
class CellSample:
    """The cell at the end of an interval (time s): per positioner (4, 3) the drives' demand and actual position
    m, velocity m/s, acceleration m/s^2 and the sliders' own load N; the ball-joint forces on the part (4, 3) N
    averaged over the interval, and their internal-force split (12,) N."""

    time: float
    demand_position: np.ndarray
    demand_velocity: np.ndarray
    demand_acceleration: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    slider_force: np.ndarray
    joint_forces: np.ndarray
    moving_force: np.ndarray
    internal_force: np.ndarray
    pose: Pose

    @property
    def axis_force(self) -> np.ndarray:
        """(4, 3) N, what each axis drive exerts: its sliders' load plus the ball-joint force (eq. 8)."""
        return self.slider_force + self.joint_forces


class SimulatedCell:
    def __init__(
        self,
        model: SystemModel,
        initial: Pose,
        stiffness: float,
        damping_ratio: float,
        bandwidth: float,
        axes_per_drive: int = 3,
        drive_type=AuthorityTrajectory,
    ):
        """axes_per_drive: 3, a positioner's drives fed as one (over ROS), or 1, a drive per axis (CiA 402); drives
        in joint_names order, each a drive_type(initial positions): the buffered trajectory under authority, or a
        CSP drive's interpolator (merging_sim.emulated_cyclic_drives)."""
        self.model = model
        self.part = CompliantPart(model, initial, stiffness=stiffness, damping_ratio=damping_ratio)
        axes = inverse_kinematics(model, initial)
        self.axes_per_drive = axes_per_drive
        self.drives = [drive_type(position) for position in axes.reshape(-1, axes_per_drive)]
        self.servos = ServoLoops(axes, bandwidth)
        self.step = SUB_STEP / int(np.ceil(SUB_STEP / self.part.max_step))
        self.steps = 0  # sub-steps taken since the grid's origin
        self.origin = 0.0  # s, the grid's origin
        # (12,) the drives' demand at time: position m, velocity m/s, acceleration m/s^2
        self.demand = (axes.copy(), np.zeros(len(axes)), np.zeros(len(axes)))

    def drive_of(self, axis: int) -> AuthorityTrajectory:
        """The drive of axis (0..11, joint_names order)."""
        return self.drives[axis // self.axes_per_drive]

    @property
    def time(self) -> float:
        """s: the instant the cell has been integrated to, on the grid."""
        return self.origin + self.steps * self.step

    def start(self, now: float) -> None:
        """Put the grid's origin at now (s), before the first advance."""
        self.origin, self.steps = now, 0

    def advance(self, end: float, events: Sequence[tuple[float, Callable[[float], None]]] = ()) -> CellSample | None:
        """Integrate to the last grid instant at or before end (s), acting on each event (time s, action) in turn
        once the cell has reached its time: action(t) with t the cell's time then (the drives hear a command when
        it was sent, also when a pause of this process is caught up). None if the cell already is at end. The
        sample's ball-joint forces are their mean over all of it."""
        total, steps = np.zeros((4, 3)), 0
        servo = None
        for time, action in events:
            if time > self.time and (segment := self._integrate(min(time, end))) is not None:
                servo, count = segment
                total, steps = total + self.part.joint_forces * count, steps + count
            action(self.time)
        segment = self._integrate(end)
        if segment is not None:
            servo, count = segment
            total, steps = total + self.part.joint_forces * count, steps + count
        if steps == 0:
            return None
        self.part.joint_forces = total / steps
        demand_position, demand_velocity, demand_acceleration = self.demand
        slider_force = slider_loads(self.model, servo.acceleration[-1])[0]
        moving, internal = self.part.internal_forces()
        return CellSample(
            self.time,
            *(x.reshape(4, 3) for x in (demand_position, demand_velocity, demand_acceleration)),
            *(x[-1].reshape(4, 3) for x in (servo.position, servo.velocity, servo.acceleration)),
            slider_force,
            self.part.joint_forces.copy(),
            moving,
            internal,
            self.part.state.pose,
        )

    def _integrate(self, end: float) -> tuple[ServoSamples, int] | None:
        """Step drives and part to the last grid instant at or before end (s): the servo samples and the number of
        sub-steps, None if there is none. self.demand: the drives' demand at the end."""
        count = int(np.floor((end - self.time) / self.step + 1e-9))
        if count < 1:
            return None
        step = self.step
        times = self.origin + step * (self.steps + np.arange(count + 1))  # the sub-steps' starts, and the end
        self.steps += count
        demands = [drive.demand(times) for drive in self.drives]
        demand_position, demand_velocity, demand_acceleration = (
            np.concatenate([demand[k] for demand in demands], axis=1) for k in range(3)
        )
        self.demand = (demand_position[-1], demand_velocity[-1], demand_acceleration[-1])
        servo = self.servos.advance(demand_position[:-1], demand_velocity[:-1], step)
        tips = servo.position.reshape(count, 4, 3) + self.model.axis_bases
        self.part.step(tips, servo.velocity.reshape(count, 4, 3), step)
        return servo, count
