"""A planned merge: consecutive rest-to-rest segments (align, dock), each a geodesic path with one time scaling.

sample(t) gives everything downstream needs at times t (s, from the plan start), analytically: the part pose and
twist, the 12 axis positions, velocities, accelerations and jerks (m, m/s, m/s^2, m/s^3) and the axis drive
forces (N): minimum-norm ball-joint forces plus each slider's own weight and inertia (dynamics.axis_forces).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from .dynamics import axis_forces
from .geodesic_path import GeodesicPath
from .pose import Pose
from .system_model import SystemModel
from .time_scaling import QuinticScaling, SCurveScaling, WarpedScaling

MIN_POINT_SPACING = 1e-3  # s


@dataclass(frozen=True)
class PlanSegment:
    """phase is 'align' or 'dock'; start_time in s from the plan start."""

    phase: str
    path: GeodesicPath
    scaling: QuinticScaling | SCurveScaling | WarpedScaling
    start_time: float

    @property
    def duration(self) -> float:
        return self.scaling.duration

    @property
    def end_time(self) -> float:
        return self.start_time + self.duration


@dataclass(frozen=True)
class PlanSamples:
    """Plan state at n times; 12-vectors in SystemModel.joint_names order."""

    time: np.ndarray
    segment: np.ndarray
    path_parameter: np.ndarray
    com_position: np.ndarray
    rotation_matrix: np.ndarray
    angular_velocity: np.ndarray
    axis_position: np.ndarray
    axis_velocity: np.ndarray
    axis_acceleration: np.ndarray
    axis_jerk: np.ndarray
    axis_force: np.ndarray

    @property
    def rotation(self) -> Rotation:
        return Rotation.from_matrix(self.rotation_matrix)


@dataclass(frozen=True)
class Plan:
    model: SystemModel
    profile: str
    segments: tuple[PlanSegment, ...]

    @property
    def duration(self) -> float:
        return self.segments[-1].end_time

    @property
    def target_pose(self) -> Pose:
        return self.segments[-1].path.end

    def phase_duration(self, phase: str) -> float:
        return float(sum(segment.duration for segment in self.segments if segment.phase == phase))

    def _segment_index(self, times: np.ndarray) -> np.ndarray:
        """(n,) the segment holding each of times."""
        starts = np.array([segment.start_time for segment in self.segments])
        return np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(self.segments) - 1)

    def _segments_at(self, times: np.ndarray, index: np.ndarray):
        """(selection, segment, (s, s_dot, s_ddot, s_dddot), rotations, derivatives, direction) for every segment
        holding some of times (index: _segment_index of times): what sample and axis_forces build on."""
        for k, segment in enumerate(self.segments):
            mask = index == k
            if not mask.any():
                continue
            if mask.all():
                mask = slice(None)  # one segment holds every sample: no copies through a boolean index
            path = segment.path
            scaled = segment.scaling.evaluate(times[mask] - segment.start_time)
            rotations = path.rotation_matrices(scaled[0])
            yield (
                mask,
                segment,
                scaled,
                rotations,
                path.axis_derivatives(scaled[0], rotations),
                (path.angular_velocity_direction(rotations)),
            )

    def _forces(self, segment: PlanSegment, scaled, rotations, direction, axis_acceleration) -> np.ndarray:
        _, sd, sdd, _ = scaled
        translation = np.outer(sdd, segment.path.translation)
        return axis_forces(
            self.model, rotations, translation, direction * sd[:, None], direction * sdd[:, None], axis_acceleration
        )

    def sample(self, times: np.ndarray) -> PlanSamples:
        times = np.atleast_1d(np.asarray(times, dtype=float))
        n = len(times)
        index = self._segment_index(times)
        s_all, p_all, w_all = np.zeros(n), np.zeros((n, 3)), np.zeros((n, 3))
        matrices = np.zeros((n, 3, 3))
        q, qd, qdd, qddd, force = (np.zeros((n, 12)) for _ in range(5))
        for mask, segment, scaled, rotations, d, direction in self._segments_at(times, index):
            s, sd, sdd, sddd = scaled
            s_all[mask] = s
            p_all[mask] = segment.path.positions(s)
            matrices[mask] = rotations
            w_all[mask] = direction * sd[:, None]
            q[mask] = d.position
            qd[mask] = d.first * sd[:, None]
            qdd[mask] = d.first * sdd[:, None] + d.second * (sd**2)[:, None]
            qddd[mask] = d.first * sddd[:, None] + 3.0 * d.second * (sd * sdd)[:, None] + d.third * (sd**3)[:, None]
            force[mask] = self._forces(segment, scaled, rotations, direction, qdd[mask])
        return PlanSamples(
            time=times,
            segment=index,
            path_parameter=s_all,
            com_position=p_all,
            rotation_matrix=matrices,
            angular_velocity=w_all,
            axis_position=q,
            axis_velocity=qd,
            axis_acceleration=qdd,
            axis_jerk=qddd,
            axis_force=force,
        )

    def axis_forces(self, times: np.ndarray) -> np.ndarray:
        """(n, 12) axis drive forces at times (s), N: sample(times).axis_force without the rest."""
        times = np.atleast_1d(np.asarray(times, dtype=float))
        force = np.zeros((len(times), 12))
        for mask, segment, scaled, rotations, d, direction in self._segments_at(times, self._segment_index(times)):
            _, sd, sdd, _ = scaled
            axis_acceleration = d.first * sdd[:, None] + d.second * (sd**2)[:, None]
            force[mask] = self._forces(segment, scaled, rotations, direction, axis_acceleration)
        return force

    def knot_times(self, point_period: float) -> np.ndarray:
        """Trajectory point times (s): every segment's ends and jerk switches, and between them at most point_period
        apart, so that a driver's quintic interpolation never spans a jerk switch (a switch closer than
        MIN_POINT_SPACING to another point is left inside its piece: a shorter piece would amplify rounding); in
        whole nanoseconds."""
        pieces = []
        for segment in self.segments:
            bounds = [0.0]
            for switch in segment.scaling.switch_times:
                if switch - bounds[-1] >= MIN_POINT_SPACING and segment.duration - switch >= MIN_POINT_SPACING:
                    bounds.append(float(switch))
            bounds.append(segment.duration)
            for low, high in itertools.pairwise(bounds):
                count = int(np.ceil((high - low) / point_period)) + 1
                pieces.append(segment.start_time + np.linspace(low, high, count))
        # whole nanoseconds, as builtin_interfaces/Duration carries them: the drivers interpolate the points at
        # exactly these times (a 0.5 ns shift of a point would move its spline's jerk by ~1e-5 relative)
        return np.unique(np.round(np.concatenate(pieces) * 1e9) / 1e9)

    def sample_times(self, rate: float) -> np.ndarray:
        """Times covering every segment at >= rate Hz, both ends of each segment included."""
        pieces = []
        for segment in self.segments:
            count = int(np.ceil(segment.duration * rate)) + 1
            pieces.append(np.linspace(segment.start_time, segment.end_time, count))
        return np.unique(np.concatenate(pieces))
