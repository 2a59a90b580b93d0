"""The panel's plan form, ROS-free: the operator's fields (mm, deg, mm/s, s: the human edge, labelled as in the
command-line tools) to a merge request in SI, and a refused request's error code to the field it concerns."""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

import numpy as np

from merging_core.cli_arguments import docking_axis
from merging_core.errors import ErrorCode, PlanningError
from merging_core.human_pose import fields, parse_pose, pose_text
from merging_core.pose import Pose

MEASURED = "measured"  # the start field's value for "from the measured part pose"
PROFILES = ("time_optimal", "quintic")
FORM_FIELDS = ("start", "target", "profile", "duration", "standoff", "docking_axis", "creep_speed")
# the field a refused request's code concerns (the rest concern the form as a whole)
FIELD_OF_CODE = {
    ErrorCode.OUT_OF_STROKE: "target",
    ErrorCode.INVALID_DURATION: "duration",
    ErrorCode.INFEASIBLE_LIMITS: "duration",
    ErrorCode.UNKNOWN_PROFILE: "profile",
    ErrorCode.INVALID_DOCKING: "standoff",
    ErrorCode.NO_MEASURED_POSE: "start",
}


class FormError(ValueError):
    """A field the form cannot turn into a request: its name and why (naming the value)."""

    def __init__(self, field: str, message: str):
        super().__init__(message)
        self.field, self.message = field, message


@dataclass(frozen=True)
class MergeForm:
    """A merge request in SI: initial None = from the measured pose; docking off when standoff is 0."""

    initial: Pose | None
    target: Pose
    profile: str
    duration: float  # s of the alignment, 0 = shortest
    standoff: float  # m
    docking_axis: np.ndarray  # (3,) direction, world frame
    creep_speed: float  # m/s

    def describe(self) -> str:
        """The request in the panel's units, as recorded with the command."""
        start = MEASURED if self.initial is None else pose_text(self.initial)
        text = f"start {start}; target {pose_text(self.target)} ({fields()}); {self.profile}"
        if self.duration > 0.0:
            text += f"; alignment {self.duration:g} s"
        if self.standoff > 0.0:
            axis = ",".join(f"{v:g}" for v in self.docking_axis)
            text += f"; docking {self.standoff * 1e3:g} mm along {axis} at {self.creep_speed * 1e3:g} mm/s"
        return text


def _number(form: dict, field: str, low: float = -math.inf) -> float:
    text = str(form.get(field, "")).strip() or "0"
    try:
        value = float(text)
    except ValueError:
        raise FormError(field, f"{field}: expected a number, got {text!r}") from None
    if not math.isfinite(value) or value < low:
        raise FormError(field, f"{field}: expected a finite number >= {low:g}, got {text!r}")
    return value


def _pose(form: dict, field: str) -> Pose:
    try:
        return parse_pose(str(form.get(field, "")).strip(), field)
    except PlanningError as error:
        raise FormError(field, error.message) from None


def parse_form(form: dict) -> MergeForm:
    """The request of the form's fields (strings, as a browser sends them); FormError names the first bad one."""
    start = str(form.get("start", MEASURED)).strip()
    initial = None if start in ("", MEASURED) else _pose(form, "start")
    profile = str(form.get("profile", PROFILES[0]))
    if profile not in PROFILES:
        raise FormError("profile", f"profile: expected one of {list(PROFILES)}, got {profile!r}")
    try:
        axis = docking_axis(str(form.get("docking_axis", "x")).strip() or "x")
    except argparse.ArgumentTypeError as error:
        raise FormError("docking_axis", str(error)) from None
    return MergeForm(
        initial=initial,
        target=_pose(form, "target"),
        profile=profile,
        duration=_number(form, "duration", 0.0),
        standoff=_number(form, "standoff", 0.0) * 1e-3,
        docking_axis=axis,
        creep_speed=_number(form, "creep_speed") * 1e-3,
    )


def field_of(code: int, message: str) -> str:
    """The form field a refused request's error code (MergePlan) concerns, or 'form'."""
    if code == ErrorCode.INVALID_POSE:
        return "start" if "initial" in message else "target"
    return FIELD_OF_CODE.get(code, "form")
