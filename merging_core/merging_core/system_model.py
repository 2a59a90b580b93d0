"""The cell: part, four positioners with world-parallel x/y/z axes, their limits. Loaded from YAML, SI units."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from scipy.spatial.transform import Rotation

from .movement_authority import AUTHORITY_MARGIN, shortest_lead

AXIS_NAMES = ("x", "y", "z")
AXIS_FIELDS = ("slider_mass", "stroke", "v_max", "a_max", "j_max", "f_max", "a_stop", "j_stop")


class ConfigError(ValueError):
    """A system file that is malformed or inconsistent; the message names the key."""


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

    path_tolerance: float = 2e-4
    heartbeat_timeout: float = 0.4
    internal_force_alarm: float = 1000.0
    authority_lead: float = 0.8


SUPERVISION_FIELDS = tuple(f.name for f in dataclasses.fields(Supervision))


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
    mpe_constant: float = 15e-6
    mpe_per_metre: float = 6e-6
    measurement_rate: float = 40.0
    averaging_window: float = 1.0
    min_targets: int = 4
    guard_band_sigmas: float = 2.0
    correction_limit: float = 2e-3
    correction_angle_limit: float = 1e-3
    goal_position_tolerance: float = 5e-5
    goal_orientation_tolerance: float = 5.2359877559829886e-05  # 0.003 deg
    max_corrections: int = 3

    def point_sigma(self, distance: np.ndarray | float) -> np.ndarray | float:
        """m: the standard deviation of each coordinate of a point measured at distance (m) from the tracker."""
        return 0.5 * (self.mpe_constant + self.mpe_per_metre * np.asarray(distance))


METROLOGY_NUMBERS = tuple(
    f.name for f in dataclasses.fields(Metrology) if f.name not in ("targets", "tracker_position")
)


@dataclass(frozen=True)
class Canopen:
    """The CiA 402 backend's buses (merging_core.cia402_profile): one CAN channel per positioner on a python-can
    interface, the node ids of its x, y, z drives, the master's node id, the SYNC and heartbeat periods (s) and the
    position encoders' increments per metre."""

    interface: str = "socketcan"
    channels: tuple[str, ...] = ("can0", "can1", "can2", "can3")
    node_ids: tuple[tuple[int, int, int], ...] = ((11, 12, 13), (21, 22, 23), (31, 32, 33), (41, 42, 43))
    master_node_id: int = 127
    sync_period: float = 0.04
    heartbeat_period: float = 0.1
    increments_per_metre: float = 1e8


CANOPEN_FIELDS = tuple(f.name for f in dataclasses.fields(Canopen))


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
    canopen: Canopen = Canopen()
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


def _number(value, key: str, *, positive: bool = False, nonnegative: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{key}: expected a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(f"{key}: must be finite, got {value}")
    if positive and value <= 0.0:
        raise ConfigError(f"{key}: must be > 0, got {value}")
    if nonnegative and value < 0.0:
        raise ConfigError(f"{key}: must be >= 0, got {value}")
    return value


def _vector(value, key: str, size: int) -> np.ndarray:
    if not isinstance(value, list | tuple) or len(value) != size:
        raise ConfigError(f"{key}: expected a list of {size} numbers, got {value!r}")
    return np.array([_number(v, f"{key}[{i}]") for i, v in enumerate(value)])


def _mapping(value, key: str) -> dict:
    if not isinstance(value, dict):
        raise ConfigError(f"{key}: expected a mapping, got {value!r}")
    return value


def _require(mapping: dict, name: str, key: str):
    if name not in mapping:
        raise ConfigError(f"{key}.{name}: missing")
    return mapping[name]


def _reject_unknown(mapping: dict, allowed: tuple[str, ...], key: str) -> None:
    unknown = sorted(set(mapping) - set(allowed))
    if unknown:
        raise ConfigError(f"{key}: unknown key(s) {unknown}; allowed: {list(allowed)}")


def _axis_limits(fields: dict, key: str) -> AxisLimits:
    _reject_unknown(fields, AXIS_FIELDS, key)
    for field in AXIS_FIELDS:
        _require(fields, field, key)
    stroke = _vector(fields["stroke"], f"{key}.stroke", 2)
    if not stroke[0] < 0.0 < stroke[1]:
        raise ConfigError(f"{key}.stroke: must satisfy min < 0 < max (0 is the nominal pose), got {list(stroke)}")
    limits = AxisLimits(
        slider_mass=_number(fields["slider_mass"], f"{key}.slider_mass", nonnegative=True),
        stroke_min=float(stroke[0]),
        stroke_max=float(stroke[1]),
        v_max=_number(fields["v_max"], f"{key}.v_max", positive=True),
        a_max=_number(fields["a_max"], f"{key}.a_max", positive=True),
        j_max=_number(fields["j_max"], f"{key}.j_max", positive=True),
        f_max=_number(fields["f_max"], f"{key}.f_max", positive=True),
        a_stop=_number(fields["a_stop"], f"{key}.a_stop", positive=True),
        j_stop=_number(fields["j_stop"], f"{key}.j_stop", positive=True),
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
    data = _mapping(data, "<root>")
    _reject_unknown(
        data,
        ("part", "gravity", "nominal_pose", "axis_defaults", "positioners", "supervision", "canopen", "metrology"),
        "<root>",
    )
    part = _mapping(_require(data, "part", "<root>"), "part")
    _reject_unknown(part, ("mass", "inertia"), "part")
    mass = _number(_require(part, "mass", "part"), "part.mass", positive=True)
    inertia_value = _require(part, "inertia", "part")
    if isinstance(inertia_value, list) and len(inertia_value) == 3 and all(isinstance(r, list) for r in inertia_value):
        inertia = np.array([_vector(row, f"part.inertia[{i}]", 3) for i, row in enumerate(inertia_value)])
    else:
        inertia = np.diag(_vector(inertia_value, "part.inertia", 3))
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
    gravity = _vector(_require(data, "gravity", "<root>"), "gravity", 3)

    nominal = _mapping(data.get("nominal_pose", {"position": [0, 0, 0], "quaternion": [0, 0, 0, 1]}), "nominal_pose")
    _reject_unknown(nominal, ("position", "quaternion"), "nominal_pose")
    nominal_position = _vector(_require(nominal, "position", "nominal_pose"), "nominal_pose.position", 3)
    nominal_rotation = _rotation(
        _vector(_require(nominal, "quaternion", "nominal_pose"), "nominal_pose.quaternion", 4),
        "nominal_pose.quaternion",
    )

    defaults = _mapping(data.get("axis_defaults", {}), "axis_defaults")
    _reject_unknown(defaults, AXIS_NAMES, "axis_defaults")
    for axis, fields in defaults.items():
        _reject_unknown(_mapping(fields, f"axis_defaults.{axis}"), AXIS_FIELDS, f"axis_defaults.{axis}")
    positioner_list = _require(data, "positioners", "<root>")
    if not isinstance(positioner_list, list) or len(positioner_list) != 4:
        raise ConfigError(f"positioners: expected a list of 4 positioners, got {positioner_list!r}")
    positioners = []
    for index, entry in enumerate(positioner_list):
        key = f"positioners[{index}]"
        entry = _mapping(entry, key)
        _reject_unknown(entry, ("name", "ball_joint", "axes"), key)
        name = _require(entry, "name", key)
        expected_name = f"positioner_{index + 1}"
        if name != expected_name:
            raise ConfigError(
                f"{key}.name: expected {expected_name!r} (joints are named positioner_<i>_<axis>), got {name!r}"
            )
        overrides = _mapping(entry.get("axes", {}), f"{key}.axes")
        _reject_unknown(overrides, AXIS_NAMES, f"{key}.axes")
        axes = []
        for axis in AXIS_NAMES:
            fields = {
                **_mapping(defaults.get(axis, {}), f"axis_defaults.{axis}"),
                **_mapping(overrides.get(axis, {}), f"{key}.axes.{axis}"),
            }
            axes.append(_axis_limits(fields, f"{key}.axes.{axis}"))
        ball_joint = _vector(_require(entry, "ball_joint", key), f"{key}.ball_joint", 3)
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
    supervision_fields = _mapping(data.get("supervision", {}), "supervision")
    _reject_unknown(supervision_fields, SUPERVISION_FIELDS, "supervision")
    supervision = Supervision(
        **{name: _number(value, f"supervision.{name}", positive=True) for name, value in supervision_fields.items()}
    )
    if supervision.heartbeat_timeout + AUTHORITY_MARGIN > shortest_lead(supervision.authority_lead) + 1e-9:
        raise ConfigError(
            f"supervision: heartbeat_timeout {supervision.heartbeat_timeout} s + {AUTHORITY_MARGIN} s exceeds the "
            f"shortest authority lead {shortest_lead(supervision.authority_lead):.3f} s (authority_lead "
            f"{supervision.authority_lead} s): the peers of a lost driver could not stop with its drives"
        )
    metrology = _metrology(_mapping(data["metrology"], "metrology")) if "metrology" in data else None
    return SystemModel(
        supervision=supervision,
        canopen=_canopen(_mapping(data.get("canopen", {}), "canopen")),
        metrology=metrology,
        part_mass=mass,
        part_inertia=inertia,
        gravity=gravity,
        positioners=tuple(positioners),
        nominal_position=nominal_position,
        nominal_rotation=nominal_rotation,
    )


def _metrology(fields: dict) -> Metrology:
    _reject_unknown(fields, ("targets", "tracker_position", *METROLOGY_NUMBERS), "metrology")
    targets_field = _mapping(_require(fields, "targets", "metrology"), "metrology.targets")
    targets = {str(name): _vector(value, f"metrology.targets.{name}", 3) for name, value in targets_field.items()}
    if len(targets) < 3:
        raise ConfigError(f"metrology.targets: at least 3 targets are needed for a pose, got {len(targets)}")
    tracker = _vector(_require(fields, "tracker_position", "metrology"), "metrology.tracker_position", 3)
    numbers = {}
    for name in METROLOGY_NUMBERS:
        if name in fields:
            value = _number(fields[name], f"metrology.{name}", positive=True)
            numbers[name] = int(value) if name in ("min_targets", "max_corrections") else value
    metrology = Metrology(targets=targets, tracker_position=tracker, **numbers)
    if not 3 <= metrology.min_targets <= len(targets):
        raise ConfigError(
            f"metrology.min_targets: {metrology.min_targets} must be between 3 and the {len(targets)} targets"
        )
    return metrology


def _node_id(value, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 127:
        raise ConfigError(f"{key}: expected a CANopen node id 1..127, got {value!r}")
    return value


def _canopen(fields: dict) -> Canopen:
    _reject_unknown(fields, CANOPEN_FIELDS, "canopen")
    default = Canopen()
    channels = fields.get("channels", list(default.channels))
    if not isinstance(channels, list) or len(channels) != 4 or not all(isinstance(c, str) and c for c in channels):
        raise ConfigError(f"canopen.channels: expected 4 channel names, one per positioner, got {channels!r}")
    node_ids = fields.get("node_ids", [list(ids) for ids in default.node_ids])
    if (
        not isinstance(node_ids, list)
        or len(node_ids) != 4
        or not all(isinstance(r, list) and len(r) == 3 for r in node_ids)
    ):
        raise ConfigError(f"canopen.node_ids: expected 4 lists of 3 node ids (x, y, z), got {node_ids!r}")
    ids = tuple(
        tuple(_node_id(v, f"canopen.node_ids[{i}][{j}]") for j, v in enumerate(r)) for i, r in enumerate(node_ids)
    )
    master = _node_id(fields.get("master_node_id", default.master_node_id), "canopen.master_node_id")
    for i, row in enumerate(ids):
        if len(set(row)) < 3 or master in row:
            raise ConfigError(
                f"canopen.node_ids[{i}]: {list(row)} must be distinct and differ from the master's {master}"
            )
    interface = fields.get("interface", default.interface)
    if not isinstance(interface, str) or not interface:
        raise ConfigError(f"canopen.interface: expected a python-can interface name, got {interface!r}")
    return Canopen(
        interface=interface,
        channels=tuple(channels),
        node_ids=ids,
        master_node_id=master,
        sync_period=_number(fields.get("sync_period", default.sync_period), "canopen.sync_period", positive=True),
        heartbeat_period=_number(
            fields.get("heartbeat_period", default.heartbeat_period), "canopen.heartbeat_period", positive=True
        ),
        increments_per_metre=_number(
            fields.get("increments_per_metre", default.increments_per_metre),
            "canopen.increments_per_metre",
            positive=True,
        ),
    )


def load_model(path: str | Path) -> SystemModel:
    """Read a system YAML file; raises ConfigError with the file name and the offending key."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as error:
        raise ConfigError(f"{path}: cannot read ({error.strerror})") from error
    except yaml.YAMLError as error:
        raise ConfigError(f"{path}: not valid YAML ({error})") from error
    try:
        return model_from_dict(data)
    except ConfigError as error:
        raise ConfigError(f"{path}: {error}") from error


def default_model_path() -> Path:
    """The shipped fuselage-section system file, installed with this package."""
    return Path(__file__).resolve().parent / "config" / "fuselage_section.yaml"
