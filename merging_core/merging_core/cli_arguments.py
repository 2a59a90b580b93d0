"""Argument parsing shared by the command-line tools, ROS-free (the human edge: mm and degrees, labelled)."""

from __future__ import annotations

import argparse
from collections.abc import Callable

import numpy as np

from .human_pose import ANGLES, DEFAULT_ANGLES, fields, parse_pose, parse_si_quaternion
from .pose import Pose

ANGLES_HELP = (
    "the attitude's angles in degrees: xyz = RX,RY,RZ, rotations about the fixed axes x, then y, then z "
    "(R = Rz Ry Rx; default); zxz = the paper's PSI,THETA,PHI, R = Rz(psi) Rx(theta) Rz(phi), singular at theta = 0"
)


def add_pose_format_options(parser: argparse.ArgumentParser, si: bool = True) -> None:
    """--angles (and --si): how the tool's poses are written."""
    parser.add_argument("--angles", choices=tuple(ANGLES), default=DEFAULT_ANGLES, help=ANGLES_HELP)
    if si:
        parser.add_argument("--si", action="store_true", help="poses are X,Y,Z m,QX,QY,QZ,QW (a unit quaternion)")


def pose_reader(args: argparse.Namespace) -> Callable[[str, str], Pose]:
    """(text, option name) -> Pose, as the options of add_pose_format_options say."""
    if getattr(args, "si", False):
        return parse_si_quaternion
    return lambda text, name: parse_pose(text, name, args.angles)


def pose_help(default: str) -> str:
    """The help of a pose option, in the default convention (--angles and --si change it)."""
    return f"{fields()} (--angles zxz: {fields('zxz')}; --si: X,Y,Z m,QX,QY,QZ,QW); default: {default}"


def docking_axis(text: str) -> np.ndarray:
    """An argparse type: 'x', '-y', ... or 'DX,DY,DZ' as a 3-vector (direction only; normalised by the planner)."""
    named = {"x": [1, 0, 0], "-x": [-1, 0, 0], "y": [0, 1, 0], "-y": [0, -1, 0], "z": [0, 0, 1], "-z": [0, 0, -1]}
    if text.lower() in named:
        return np.array(named[text.lower()], dtype=float)
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError as error:
        raise argparse.ArgumentTypeError(f"docking axis: expected x|y|z|-x|-y|-z or DX,DY,DZ, got {text!r}") from error
    if len(values) != 3:
        raise argparse.ArgumentTypeError(f"docking axis: expected 3 components, got {text!r}")
    return np.array(values)


# Options whose values may start with "-" ("-5,0,0,...", "-x"), which argparse would otherwise take for an option.
SIGNED_VALUE_OPTIONS = ("--initial", "--target", "--docking-axis", "--part-pose")


def attach_signed_values(argv: list[str]) -> list[str]:
    """["--initial", "-5,0,0,0,0,0"] -> ["--initial=-5,0,0,0,0,0"]."""
    joined, rest = [], list(argv)
    while rest:
        word = rest.pop(0)
        if word in SIGNED_VALUE_OPTIONS and rest:
            word = f"{word}={rest.pop(0)}"
        joined.append(word)
    return joined
