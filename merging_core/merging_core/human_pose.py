"""Poses at the human edges (command lines, the panel, printed figures), ROS-free: position in mm, attitude in
degrees as Rx, Ry, Rz, the rotations about the fixed world axes x, then y, then z (R = Rz(rz) Ry(ry) Rx(rx)), as
laser-tracker software and CNC controls give small rotations: a 0.3 deg tilt about x is 0.3,0,0, and the nominal
pose where every merge ends is regular (the convention is singular only at ry = +/-90 deg).

The paper's ZXZ Euler angles PSI, THETA, PHI (R = Rz(psi) Rx(theta) Rz(phi)) only when asked for (`--angles zxz`):
they are singular at theta = 0, where psi and phi share one rotation. Everything inside is SI with scipy Rotations;
the poses on the topics and in the bags are quaternions."""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from .errors import ErrorCode, PlanningError
from .pose import Pose

ANGLES = {"xyz": ("RX", "RY", "RZ"), "zxz": ("PSI", "THETA", "PHI")}  # convention -> the names of its angles
DEFAULT_ANGLES = "xyz"
SCIPY_SEQUENCE = {"xyz": "xyz", "zxz": "ZXZ"}  # lower case: fixed axes; upper case: moving axes
DIGITS = 6  # decimals of mm and deg written (1 nm, 1 micro-degree)


def fields(angles: str = DEFAULT_ANGLES) -> str:
    """The six fields of a pose in the convention, labelled: 'X,Y,Z mm,RX,RY,RZ deg'."""
    return "X,Y,Z mm," + ",".join(ANGLES[angles]) + " deg"


LOCKED = 1e-12  # below this the outer angle's sine and cosine are rounding: at the singularity


def angles_deg(rotation: Rotation, angles: str = DEFAULT_ANGLES) -> np.ndarray:
    """(3,) deg of the rotation in the convention, exact to the last digits at and near its singularity (scipy's
    as_euler treats 2e-7 rad from it as locked and is off by twice that distance there): the middle angle and one
    outer angle from the matrix, the other outer angle fitted to the rest, so that the three always compose the
    rotation. At the singularity the last angle is 0 and the first takes the whole rotation about the common axis."""
    m = rotation.as_matrix()
    if angles == "xyz":  # R = Rz(rz) Ry(ry) Rx(rx): row 1 of Rz(-rz) R is (0, cos rx, -sin rx)
        cosine = math.hypot(m[0, 0], m[1, 0])
        rz = math.atan2(m[1, 0], m[0, 0]) if cosine > LOCKED else 0.0
        ry = math.atan2(-m[2, 0], cosine)
        row = Rotation.from_rotvec([0.0, 0.0, -rz]).as_matrix()[1] @ m
        values = (math.atan2(-row[2], row[1]), ry, rz)
    else:  # R = Rz(psi) Rx(theta) Rz(phi): column 0 of R Rz(-phi) is (cos psi, sin psi, 0)
        phi = math.atan2(m[2, 0], m[2, 1]) if math.hypot(m[2, 0], m[2, 1]) > LOCKED else 0.0
        theta = math.atan2(math.hypot(m[0, 2], m[1, 2]), m[2, 2])
        column = m @ Rotation.from_rotvec([0.0, 0.0, -phi]).as_matrix()[:, 0]
        values = (math.atan2(column[1], column[0]), theta, phi)
    return np.degrees(values)


def parse_numbers(text: str, name: str, labels: str) -> list[float]:
    """Comma-separated finite numbers, as many as labels names ('X,Y,Z mm,RX,RY,RZ deg'); PlanningError naming
    the text otherwise."""
    count = labels.count(",") + 1
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise PlanningError(ErrorCode.INVALID_POSE, f"{name}: expected {count} finite numbers {labels}, got {text!r}")
    return values


def parse_pose(text: str, name: str, angles: str = DEFAULT_ANGLES) -> Pose:
    """'X,Y,Z,A,B,C': position in mm, attitude in degrees in the convention (Rx,Ry,Rz unless angles is 'zxz')."""
    values = parse_numbers(text, name, fields(angles))
    rotation = Rotation.from_euler(SCIPY_SEQUENCE[angles], values[3:], degrees=True)
    return Pose(np.array(values[:3]) * 1e-3, rotation)


def parse_si_quaternion(text: str, name: str) -> Pose:
    """'X,Y,Z,QX,QY,QZ,QW' with position in m and a unit quaternion."""
    values = parse_numbers(text, name, "X,Y,Z m,QX,QY,QZ,QW")
    return Pose.from_position_quaternion(values[:3], values[3:], name)


def pose_values(pose: Pose, angles: str = DEFAULT_ANGLES) -> np.ndarray:
    """(6,) mm and deg of the pose in the convention."""
    return np.concatenate([pose.position * 1e3, angles_deg(pose.rotation, angles)])


def pose_text(pose: Pose, angles: str = DEFAULT_ANGLES) -> str:
    """X,Y,Z mm and the angles in deg, to DIGITS decimals, that parse_pose reads back as the same pose."""
    return ",".join(number_text(v) for v in pose_values(pose, angles))


def number_text(value: float) -> str:
    """A figure to DIGITS decimals without trailing zeros ('0' for what rounds to zero)."""
    text = f"{value:.{DIGITS}f}".rstrip("0").rstrip(".")
    return "0" if text in ("", "-0") else text
