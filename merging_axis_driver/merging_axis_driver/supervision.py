"""Fault detection of one driver, ROS-free: any of these starts a coordinated path-consistent stop.

- following error |reference - measured| above the path tolerance on any axis;
- a peer driver's heartbeat (its DriveCommand stream) silent for longer than the heartbeat timeout while moving;
- the reports of this driver's own drives (the drive feed) silent for longer than the timeout while moving;
(silences in s, as counted by the watchdog clock: time the watching driver was itself stalled is left out)
- an axis drive force above its limit;
- an axis drive force that departs from the planned one by more than the internal-force alarm (the signature of
  axes that no longer move together: about stiffness x speed, 50 kN/s with the default cell).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from merging_core.system_model import Supervision


@dataclass(frozen=True)
class SupervisionLimits:
    """The cell's Supervision (merging_core.system_model) and this positioner's axis force limits."""

    path_tolerance: float  # m
    heartbeat_timeout: float  # s
    force_limits: np.ndarray  # (3,) N
    internal_force_alarm: float  # N beyond the planned axis force

    @classmethod
    def of(cls, supervision: Supervision, force_limits: np.ndarray) -> SupervisionLimits:
        return cls(
            supervision.path_tolerance, supervision.heartbeat_timeout, force_limits, supervision.internal_force_alarm
        )


def silent_signals(
    limits: SupervisionLimits, peer_silence: dict[str, float], drive_feed_silence: float | None
) -> str | None:
    """Every watched signal silent beyond the heartbeat timeout, in one message (silences in s), or None: when a
    sender and this driver's own drive feed fall silent together, the operator sees both."""
    texts = [
        f"heartbeat of {peer} missing for {silence * 1e3:.0f} ms"
        for peer, silence in sorted(peer_silence.items())
        if silence > limits.heartbeat_timeout
    ]
    if drive_feed_silence is not None and drive_feed_silence > limits.heartbeat_timeout:
        texts.append(f"drive feed missing for {drive_feed_silence * 1e3:.0f} ms")
    if not texts:
        return None
    return ", ".join(texts) + f" (timeout {limits.heartbeat_timeout * 1e3:.0f} ms)"


def detect_fault(
    limits: SupervisionLimits,
    joint_names: list[str],
    following_error: np.ndarray,
    axis_force: np.ndarray,
    peer_silence: dict[str, float],
    drive_feed_silence: float | None,
    planned_force: np.ndarray | None = None,
) -> str | None:
    """A message naming the value and the limit, or None. Lengths in m, forces in N, silences in s."""
    error = np.abs(following_error)
    worst = int(np.argmax(error))
    if error[worst] > limits.path_tolerance:
        return (
            f"{joint_names[worst]}: following error {error[worst] * 1e3:.3f} mm exceeds the path tolerance "
            f"{limits.path_tolerance * 1e3:.3f} mm"
        )
    silent = silent_signals(limits, peer_silence, drive_feed_silence)
    if silent is not None:
        return silent
    if limits.force_limits is not None:
        ratio = np.abs(axis_force) / limits.force_limits
        worst = int(np.argmax(ratio))
        if ratio[worst] > 1.0:
            return (
                f"{joint_names[worst]}: axis force {axis_force[worst]:.0f} N exceeds its limit "
                f"{limits.force_limits[worst]:.0f} N"
            )
    if planned_force is not None and drive_feed_silence is not None:
        excess = np.abs(axis_force - planned_force)
        worst = int(np.argmax(excess))
        if excess[worst] > limits.internal_force_alarm:
            return (
                f"{joint_names[worst]}: axis force {axis_force[worst]:.0f} N departs from the planned "
                f"{planned_force[worst]:.0f} N by {excess[worst]:.0f} N (alarm {limits.internal_force_alarm:.0f} N)"
            )
    return None
