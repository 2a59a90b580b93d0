"""Random cells for property tests (hypothesis): ball-joint layouts off the rectangle, full inertia tensors with
products of inertia, unequal slider masses, non-identity nominal poses, and poses around them."""

from __future__ import annotations

import dataclasses

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from merging_core.joint_trajectory import AxisState, ReceivedTrajectory, accept_trajectory
from merging_core.pose import Pose
from merging_core.system_model import SystemModel, model_from_dict

AXIS = {"v_max": 0.010, "a_max": 0.010, "j_max": 0.050, "a_stop": 0.050, "j_stop": 1.0}


def _axis(mass: float, stroke: float, force: float) -> dict:
    return {"slider_mass": mass, "stroke": [-stroke, stroke], "f_max": force, **AXIS}


@st.composite
def cells(draw, stroke: float = 0.3) -> SystemModel:
    """A fuselage-like cell with every symmetry broken: joints jittered by up to 1 m (still well spread), an inertia
    tensor rotated by a random attitude (products of inertia), each slider mass drawn separately, a nominal pose
    off the world origin and rotated."""
    unit = st.floats(-1.0, 1.0)
    corners = np.array([[3.0, 1.5, -2.0], [3.0, -1.5, -2.0], [-3.0, -1.5, -2.0], [-3.0, 1.5, -2.0]])
    joints = corners + np.array(draw(st.lists(st.tuples(unit, unit, unit), min_size=4, max_size=4)))
    principal = np.array([draw(st.floats(1.5e4, 2.5e4)), draw(st.floats(3e4, 4e4)), draw(st.floats(3e4, 4e4))])
    frame = Rotation.from_rotvec(np.array(draw(st.tuples(unit, unit, unit))) * 0.5).as_matrix()
    inertia = frame @ np.diag(principal) @ frame.T
    mass = draw(st.floats(2000.0, 8000.0))
    nominal = Rotation.from_rotvec(np.array(draw(st.tuples(unit, unit, unit))) * 0.05)
    positioners = []
    for index, joint in enumerate(joints):
        masses = [draw(st.floats(50.0, 800.0)) for _ in range(3)]
        positioners.append(
            {
                "name": f"positioner_{index + 1}",
                "ball_joint": joint.tolist(),
                "axes": {
                    "x": _axis(masses[0], stroke, 2e4),
                    "y": _axis(masses[1], stroke, 2e4),
                    "z": _axis(masses[2], stroke, 1e5),
                },
            }
        )
    return model_from_dict(
        {
            "part": {"mass": mass, "inertia": inertia.tolist()},
            "gravity": [0.0, 0.0, -9.80665],
            "nominal_pose": {
                "position": (np.array(draw(st.tuples(unit, unit, unit))) * 0.5).tolist(),
                "quaternion": nominal.as_quat().tolist(),
            },
            "positioners": positioners,
        }
    )


@st.composite
def poses_near(draw, model: SystemModel, offset: float = 0.03, angle: float = 0.01) -> Pose:
    """A pose within offset m and angle rad (per rotation-vector component) of the cell's nominal pose."""
    position = np.array(draw(st.tuples(*[st.floats(-offset, offset)] * 3)))
    rotation = Rotation.from_rotvec(np.array(draw(st.tuples(*[st.floats(-angle, angle)] * 3))))
    return Pose(model.nominal_position + position, rotation * model.nominal_rotation)


@st.composite
def merges(draw, angle: float = 0.01, stroke: float = 0.3):
    model = draw(cells(stroke=stroke))
    initial, target = draw(poses_near(model, angle=angle)), draw(poses_near(model, angle=angle))
    assume(np.linalg.norm(initial.position - target.position) > 1e-3)  # something to move
    return model, initial, target


def with_force_limits(model: SystemModel, limits: np.ndarray) -> SystemModel:
    """model with the 12 axis force limits (N) replaced."""
    positioners = tuple(
        dataclasses.replace(
            p, axes=tuple(dataclasses.replace(a, f_max=float(limits[3 * i + k])) for k, a in enumerate(p.axes))
        )
        for i, p in enumerate(model.positioners)
    )
    return dataclasses.replace(model, positioners=positioners)


def accepted_trajectories(model: SystemModel, verified, start: float, with_forces: bool = False) -> list:
    """The four 3-axis trajectories of a verified plan as a driver accepts them (merging_core.joint_trajectory),
    starting at start (s), with the planned axis forces as their efforts when asked."""
    points = verified.report.points
    forces = np.asarray(verified.plan.axis_forces(points.time)) if with_forces else None
    result = []
    for index, positioner in enumerate(model.positioners):
        columns = slice(3 * index, 3 * index + 3)
        received = ReceivedTrajectory(
            positioner.joint_names,
            start,
            list(points.time),
            points.axis_position[:, columns].tolist(),
            points.axis_velocity[:, columns].tolist(),
            points.axis_acceleration[:, columns].tolist(),
            None if forces is None else forces[:, columns].tolist(),
        )
        rest = AxisState(points.axis_position[0, columns], np.zeros(3), np.zeros(3))
        result.append(accept_trajectory(received, positioner.joint_names, positioner.stroke, 0.0, rest))
    return result
