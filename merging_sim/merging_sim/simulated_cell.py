"""The simulated cell, ROS-free: the 12 drives and the compliant part integrated together in one loop (SI units,
world frame, times in s of the common clock).

Every sub-step (at most SUB_STEP, and short enough for the stiffest mode of the part on its joints) first advances
the drives, which execute their trajectories under authority, then the part under the tips they reach. Tips and
part therefore never disagree because of process scheduling: a pause of the simulating process is caught up by
stepping the whole cell through the gap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from merging_core.dynamics import slider_loads
from merging_core.kinematics import inverse_kinematics
from merging_core.pose import Pose
from merging_core.system_model import SystemModel

from .part_dynamics import CompliantPart
from .simulated_drive import ServoLoops, SimulatedDrive

SUB_STEP = 1e-3  # s, the longest integration step (bandwidth 100 rad/s x 1 ms = 0.1 rad)


@dataclass(frozen=True)
class CellSample:
    """The cell at the end of an interval (time s): per positioner (4, 3) the drives' demand and actual position
    m, velocity m/s, acceleration m/s^2 and the axis forces N (slider loads plus the ball-joint force); the
    ball-joint forces on the part (4, 3) N averaged over the interval, and their internal-force split (12,) N."""

    time: float
    demand_position: np.ndarray
    demand_velocity: np.ndarray
    demand_acceleration: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    axis_force: np.ndarray
    joint_forces: np.ndarray
    moving_force: np.ndarray
    internal_force: np.ndarray
    pose: Pose


class SimulatedCell:
    def __init__(
        self,
        model: SystemModel,
        initial: Pose,
        stiffness: float,
        damping_ratio: float,
        bandwidth: float,
    ):
        self.model = model
        self.part = CompliantPart(model, initial, stiffness=stiffness, damping_ratio=damping_ratio)
        axes = inverse_kinematics(model, initial)
        self.drives = [SimulatedDrive(position) for position in axes.reshape(4, 3)]
        self.servos = ServoLoops(axes, bandwidth)
        self.step = min(SUB_STEP, self.part.max_step)

    def advance(self, start: float, end: float) -> CellSample:
        """Integrate from start to end (s) in equal sub-steps of at most self.step."""
        count = max(1, int(np.ceil((end - start) / self.step - 1e-9)))
        step = (end - start) / count
        times = start + step * np.arange(count + 1)  # the sub-steps' starts, and the end
        demands = [drive.demand(times) for drive in self.drives]
        demand_position, demand_velocity, demand_acceleration = (
            np.concatenate([demand[k] for demand in demands], axis=1) for k in range(3)
        )
        servo = self.servos.advance(demand_position[:-1], demand_velocity[:-1], step)
        tips = servo.position.reshape(count, 4, 3) + self.model.axis_bases
        self.part.step(tips, servo.velocity.reshape(count, 4, 3), step)
        axis_force = slider_loads(self.model, servo.acceleration[-1])[0] + self.part.joint_forces
        moving, internal = self.part.internal_forces()
        return CellSample(
            end,
            *(x[-1].reshape(4, 3) for x in (demand_position, demand_velocity, demand_acceleration)),
            *(x[-1].reshape(4, 3) for x in (servo.position, servo.velocity, servo.acceleration)),
            axis_force,
            self.part.joint_forces.copy(),
            moving,
            internal,
            self.part.state.pose,
        )
