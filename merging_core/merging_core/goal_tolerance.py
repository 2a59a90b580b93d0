"""The merge's goal tolerance: how close the measured part must end to the target pose (the domain's 0.1 mm and
0.001 deg unless a goal asks for another)."""

from __future__ import annotations

import math
from dataclasses import dataclass

POSITION_TOLERANCE = 1e-4  # m
ORIENTATION_TOLERANCE = math.radians(0.001)  # rad


@dataclass(frozen=True)
class GoalTolerance:
    position: float = POSITION_TOLERANCE  # m
    orientation: float = ORIENTATION_TOLERANCE  # rad

    @classmethod
    def requested(cls, position: float, orientation: float) -> GoalTolerance:
        """From a goal's fields: 0 takes the default; a negative or non-finite value raises ValueError naming it."""
        for name, value in (("goal_position_tolerance", position), ("goal_orientation_tolerance", orientation)):
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f"{name} = {value!r}: must be finite and >= 0 (0 = default)")
        return cls(position or POSITION_TOLERANCE, orientation or ORIENTATION_TOLERANCE)

    def holds(self, position_error: float, orientation_error: float) -> bool:
        """position_error m and orientation_error rad within the tolerance."""
        return position_error <= self.position and orientation_error <= self.orientation

    def label(self) -> str:
        """For people: '0.1 mm / 0.001 deg'."""
        return f"{self.position * 1e3:g} mm / {math.degrees(self.orientation):g} deg"
