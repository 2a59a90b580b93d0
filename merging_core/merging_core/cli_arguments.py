"""Argument parsing shared by the command-line tools, ROS-free (the human edge: mm and degrees, labelled)."""

from __future__ import annotations

import argparse

import numpy as np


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
SIGNED_VALUE_OPTIONS = ("--initial", "--target", "--docking-axis")


def attach_signed_values(argv: list[str]) -> list[str]:
    """["--initial", "-5,0,0,0,0,0"] -> ["--initial=-5,0,0,0,0,0"]."""
    joined, rest = [], list(argv)
    while rest:
        word = rest.pop(0)
        if word in SIGNED_VALUE_OPTIONS and rest:
            word = f"{word}={rest.pop(0)}"
        joined.append(word)
    return joined
