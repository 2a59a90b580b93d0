"""The cell: part, four positioners with world-parallel x/y/z axes, their limits. Loaded from YAML, SI units."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from .canopen_config import canopen_from_dict
from .config_fields import (
    ConfigError,
    load_section,
    mapping,
    number,
    read_settings,
    reject_unknown,
    require,
    setting,
    vector,
)
from .movement_authority import AUTHORITY_MARGIN, shortest_lead

AXIS_NAMES = ("x", "y", "z")
AXIS_FIELDS = ("slider_mass", "stroke", "v_max", "a_max", "j_max", "f_max", "a_stop", "j_stop")


@dataclass(frozen=True)
class AxisLimits:
    """One axis: slider mass (kg), stroke (m, axis coordinate), v (m/s), a (m/s^2), jerk (m/s^3), force (N), and the
    e-stop limits of a coordinated stop a_stop (m/s^2, >= a_max) and j_stop (m/s^3, >= j_max)."""

    slider_mass: float
    stroke_min: float
    stroke_max: float
    v_max: float
    a_max: float
    j_max: float
    f_max: float
    a_stop: float
    j_stop: float


@dataclass(frozen=True)
class Supervision:
    """What makes the drivers stop the cell: following error beyond path_tolerance (m); a peer driver or its own
    drive feed silent for heartbeat_timeout (s); an axis force departing from the planned one by
    internal_force_alarm (N). authority_lead (s) is how far ahead of now each drive may execute its trajectory
    before it must stand still (merging_core.movement_authority): a driver stalled for less than heartbeat_timeout
    changes nothing in the motion, and heartbeat_timeout + AUTHORITY_MARGIN within the shortest lead leaves the peers
    of a lost driver the time to stop on the same ramp as its drives."""

    path_tolerance: float = setting(2e-4, "m", "following error beyond which a driver stops the cell")
    heartbeat_timeout: float = setting(0.4, "s", "silence of a peer driver or of the drive feed that stops the cell")
    internal_force_alarm: float = setting(1000.0, "N", "axis force departure from the planned one that stops the cell")
    authority_lead: float = setting(0.8, "s", "how far ahead the drives may execute before they must stand still")

    def check(self) -> None:
        """ConfigError unless a lost driver's peers can stop with its drives: heartbeat_timeout + AUTHORITY_MARGIN
        within the shortest authority lead."""
        if self.heartbeat_timeout + AUTHORITY_MARGIN > shortest_lead(self.authority_lead) + 1e-9:
            raise ConfigError(
                f"supervision: heartbeat_timeout {self.heartbeat_timeout} s + {AUTHORITY_MARGIN} s exceeds the "
                f"shortest authority lead {shortest_lead(self.authority_lead):.3f} s (authority_lead "
                f"{self.authority_lead} s): the peers of a lost driver could not stop with its drives"
            )


@dataclass(frozen=True)
class Metrology:
    """The cell's laser tracker and the reflector targets on the part (measurement-assisted alignment).

    targets: name -> position in the part frame (m). tracker_position: the tracker's station in the world frame (m).
    Noise: the tracker's maximum permissible error of a 3D point, mpe_constant + mpe_per_metre x distance (Leica
    AT960 datasheet: +/-(15 um + 6 um/m)), taken as 2 sigma of each coordinate. Targets are measured one after the
    other at measurement_rate (Hz); a target's measurements of the last averaging_window (s) are averaged (the part
    stands still when it is measured), older than that they are not used. min_targets: fewer fresh targets give no
    pose; a pose is within a tolerance when its error plus guard_band_sigmas of its uncertainty is (the guard band
    of ISO 14253-1). A correction move larger than correction_limit (m) or correction_angle_limit (rad) is
    refused as a sign of a wrong measurement. goal_position_tolerance (m) and goal_orientation_tolerance (rad):
    the measured loop's defaults; max_corrections: its default number of correction moves."""

    targets: dict[str, np.ndarray]
    tracker_position: np.ndarray
    mpe_constant: float = setting(15e-6, "m", "tracker's maximum permissible error, constant part")
    mpe_per_metre: float = setting(6e-6, "m/m", "tracker's maximum permissible error per metre of distance")
    measurement_rate: float = setting(40.0, "Hz", "targets measured per second, one after the other")
    averaging_window: float = setting(1.0, "s", "a target's measurements of this long are averaged")
    min_targets: int = setting(4, "", "fewer fresh targets give no pose", "count")
    guard_band_sigmas: float = setting(2.0, "", "uncertainty multiples added to the error (ISO 14253-1)")
    correction_limit: float = setting(2e-3, "m", "a larger correction move is refused as a wrong measurement")
    correction_angle_limit: float = setting(1e-3, "rad", "a larger correction rotation is refused likewise")
    goal_position_tolerance: float = setting(5e-5, "m", "the measured loop's default position tolerance")
    goal_orientation_tolerance: float = setting(5.2359877559829886e-05, "rad", "its orientation one (0.003 deg)")
    max_corrections: int = setting(3, "", "the measured loop's default number of correction moves", "count")

    def point_sigma(self, distance: np.ndarray | float) -> np.ndarray | float:
        """m: the standard deviation of each coordinate of a point measured at distance (m) from the tracker."""
        return 0.5 * (self.mpe_constant + self.mpe_per_metre * np.asarray(distance))


@dataclass(frozen=True)
class Positioner:
    """A 3-axis positioner: ball-joint centre in the part frame (m) and its x, y, z axes."""

    name: str
    ball_joint: np.ndarray
    axes: tuple[AxisLimits, AxisLimits, AxisLimits]

    @property
    def joint_names(self) -> list[str]:
        """<name>_x, <name>_y, <name>_z."""
        return [f"{self.name}_{axis}" for axis in AXIS_NAMES]

    @property
    def stroke(self) -> tuple[np.ndarray, np.ndarray]:
        """(3,) lower and (3,) upper stroke ends of x, y, z, m (axis coordinates)."""
        return np.array([a.stroke_min for a in self.axes]), np.array([a.stroke_max for a in self.axes])

    @property
    def slider_mass_matrix(self) -> np.ndarray:
        """The paper's m_i (kg): x carries y carries z."""
        mx, my, mz = (axis.slider_mass for axis in self.axes)
        return np.diag([mx + my + mz, my + mz, mz])


@dataclass(frozen=True)
class SystemModel:
    """Part (mass kg, inertia kg m^2 about the CoM in part axes), gravity (m/s^2), positioners, nominal pose, and
    the supervision limits of its drivers."""

    part_mass: float
    part_inertia: np.ndarray
    gravity: np.ndarray
    positioners: tuple[Positioner, ...]
    nominal_position: np.ndarray
    nominal_rotation: Rotation
    supervision: Supervision = Supervision()
    metrology: Metrology | None = None
    # (4, 3) m added to each axis base: zero in a planning model; a simulated cell's calibration error
    base_offsets: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((4, 3)))

    @property
    def joint_names(self) -> list[str]:
        """positioner_<i>_<x|y|z>, the order of every 12-vector."""
        return [name for p in self.positioners for name in p.joint_names]

    @property
    def ball_joints(self) -> np.ndarray:
        """(4, 3) ball-joint centres in the part frame, m."""
        return np.array([p.ball_joint for p in self.positioners])

    @property
    def axis_bases(self) -> np.ndarray:
        """(4, 3) world position of each ball joint at the nominal pose: axis coordinate zero, m."""
        return self.nominal_rotation.apply(self.ball_joints) + self.nominal_position + self.base_offsets

    def axis_limit(self, field: str) -> np.ndarray:
        """A field of AxisLimits for all 12 axes, in joint_names order."""
        return np.array([getattr(axis, field) for p in self.positioners for axis in p.axes])


def _axis_limits(fields: dict, key: str) -> AxisLimits:
    reject_unknown(fields, AXIS_FIELDS, key)
    for field in AXIS_FIELDS:
        require(fields, field, key)
    stroke = vector(fields["stroke"], f"{key}.stroke", 2)
    if not stroke[0] < 0.0 < stroke[1]:
        raise ConfigError(f"{key}.stroke: must satisfy min < 0 < max (0 is the nominal pose), got {list(stroke)}")
    limits = AxisLimits(
        slider_mass=number(fields["slider_mass"], f"{key}.slider_mass", nonnegative=True),
        stroke_min=float(stroke[0]),
        stroke_max=float(stroke[1]),
        v_max=number(fields["v_max"], f"{key}.v_max", positive=True),
        a_max=number(fields["a_max"], f"{key}.a_max", positive=True),
        j_max=number(fields["j_max"], f"{key}.j_max", positive=True),
        f_max=number(fields["f_max"], f"{key}.f_max", positive=True),
        a_stop=number(fields["a_stop"], f"{key}.a_stop", positive=True),
        j_stop=number(fields["j_stop"], f"{key}.j_stop", positive=True),
    )
    for stop, motion in (("a_stop", "a_max"), ("j_stop", "j_max")):
        if getattr(limits, stop) < getattr(limits, motion):
            raise ConfigError(
                f"{key}.{stop}: {getattr(limits, stop)} must be >= {motion} {getattr(limits, motion)} "
                "(a stop may brake at least as hard as the motion accelerates)"
            )
    return limits


def _rotation(quaternion: np.ndarray, key: str) -> Rotation:
    norm = float(np.linalg.norm(quaternion))
    if abs(norm - 1.0) > 1e-6:
        raise ConfigError(f"{key}: quaternion must be unit (|q| = 1 within 1e-6), got |q| = {norm:.9g}")
    return Rotation.from_quat(quaternion)


def model_from_dict(data: dict) -> SystemModel:
    """Validate a parsed system file and build the model; raises ConfigError naming the key."""
    data = mapping(data, "<root>")
    reject_unknown(
        data,
        ("part", "gravity", "nominal_pose", "axis_defaults", "positioners", "supervision", "canopen", "metrology"),
        "<root>",
    )
    part = mapping(require(data, "part", "<root>"), "part")
    reject_unknown(part, ("mass", "inertia"), "part")
    mass = number(require(part, "mass", "part"), "part.mass", positive=True)
    inertia_value = require(part, "inertia", "part")
    if isinstance(inertia_value, list) and len(inertia_value) == 3 and all(isinstance(r, list) for r in inertia_value):
        inertia = np.array([vector(row, f"part.inertia[{i}]", 3) for i, row in enumerate(inertia_value)])
    else:
        inertia = np.diag(vector(inertia_value, "part.inertia", 3))
    if not np.allclose(inertia, inertia.T, rtol=0.0, atol=1e-9 * np.abs(inertia).max()):
        raise ConfigError("part.inertia: must be symmetric")
    eigenvalues = np.linalg.eigvalsh(inertia)
    if eigenvalues.min() <= 0.0:
        raise ConfigError(f"part.inertia: must be positive definite, eigenvalues {eigenvalues.tolist()}")
    if eigenvalues[0] + eigenvalues[1] < eigenvalues[2] * (1.0 - 1e-9):
        raise ConfigError(
            f"part.inertia: principal moments {eigenvalues.tolist()} kg m^2 violate the triangle inequality "
            "A + B >= C that every rigid body satisfies"
        )
    gravity = vector(require(data, "gravity", "<root>"), "gravity", 3)

    nominal = mapping(data.get("nominal_pose", {"position": [0, 0, 0], "quaternion": [0, 0, 0, 1]}), "nominal_pose")
    reject_unknown(nominal, ("position", "quaternion"), "nominal_pose")
    nominal_position = vector(require(nominal, "position", "nominal_pose"), "nominal_pose.position", 3)
    nominal_rotation = _rotation(
        vector(require(nominal, "quaternion", "nominal_pose"), "nominal_pose.quaternion", 4),
        "nominal_pose.quaternion",
    )

    defaults = mapping(data.get("axis_defaults", {}), "axis_defaults")
    reject_unknown(defaults, AXIS_NAMES, "axis_defaults")
    for axis, fields in defaults.items():
        reject_unknown(mapping(fields, f"axis_defaults.{axis}"), AXIS_FIELDS, f"axis_defaults.{axis}")
    positioner_list = require(data, "positioners", "<root>")
    if not isinstance(positioner_list, list) or len(positioner_list) != 4:
        raise ConfigError(f"positioners: expected a list of 4 positioners, got {positioner_list!r}")
    positioners = []
    for index, entry in enumerate(positioner_list):
        key = f"positioners[{index}]"
        entry = mapping(entry, key)
        reject_unknown(entry, ("name", "ball_joint", "axes"), key)
        name = require(entry, "name", key)
        expected_name = f"positioner_{index + 1}"
        if name != expected_name:
            raise ConfigError(
                f"{key}.name: expected {expected_name!r} (joints are named positioner_<i>_<axis>), got {name!r}"
            )
        overrides = mapping(entry.get("axes", {}), f"{key}.axes")
        reject_unknown(overrides, AXIS_NAMES, f"{key}.axes")
        axes = []
        for axis in AXIS_NAMES:
            fields = {
                **mapping(defaults.get(axis, {}), f"axis_defaults.{axis}"),
                **mapping(overrides.get(axis, {}), f"{key}.axes.{axis}"),
            }
            axes.append(_axis_limits(fields, f"{key}.axes.{axis}"))
        ball_joint = vector(require(entry, "ball_joint", key), f"{key}.ball_joint", 3)
        positioners.append(Positioner(name=name, ball_joint=ball_joint, axes=tuple(axes)))

    ball_joints = np.array([p.ball_joint for p in positioners])
    distances = np.linalg.norm(ball_joints[:, None, :] - ball_joints[None, :, :], axis=-1)
    closest = distances[~np.eye(4, dtype=bool)].min()
    if closest < 1e-3:
        raise ConfigError(f"positioners: two ball joints closer than 1 mm ({closest:.3g} m)")
    centred = ball_joints - ball_joints.mean(axis=0)
    if np.linalg.matrix_rank(centred, tol=1e-6) < 2:
        raise ConfigError(
            "positioners: ball joints are collinear; the part's rotation about that line is not controlled"
        )
    supervision = Supervision(
        **read_settings(Supervision, mapping(data.get("supervision", {}), "supervision"), "supervision")
    )
    supervision.check()
    canopen_from_dict(data.get("canopen", {}))  # the CAN settings are checked with the file, kept apart
    metrology = _metrology(mapping(data["metrology"], "metrology")) if "metrology" in data else None
    return SystemModel(
        supervision=supervision,
        metrology=metrology,
        part_mass=mass,
        part_inertia=inertia,
        gravity=gravity,
        positioners=tuple(positioners),
        nominal_position=nominal_position,
        nominal_rotation=nominal_rotation,
    )


def _metrology(fields: dict) -> Metrology:
    numbers = read_settings(Metrology, fields, "metrology", ("targets", "tracker_position"))
    targets_field = mapping(require(fields, "targets", "metrology"), "metrology.targets")
    targets = {str(name): vector(value, f"metrology.targets.{name}", 3) for name, value in targets_field.items()}
    if len(targets) < 3:
        raise ConfigError(f"metrology.targets: at least 3 targets are needed for a pose, got {len(targets)}")
    tracker = vector(require(fields, "tracker_position", "metrology"), "metrology.tracker_position", 3)
    metrology = Metrology(targets=targets, tracker_position=tracker, **numbers)
    if not 3 <= metrology.min_targets <= len(targets):
        raise ConfigError(
            f"metrology.min_targets: {metrology.min_targets} must be between 3 and the {len(targets)} targets"
        )
    return metrology


def load_model(path: str | Path) -> SystemModel:
    """Read a system YAML file; raises ConfigError with the file name and the offending key."""
    return load_section(path, model_from_dict)


def default_model_path() -> Path:
    """The shipped fuselage-section system file, installed with this package."""
    return Path(__file__).resolve().parent / "config" / "fuselage_section.yaml"
