"""Planning errors with the codes of merging_interfaces/msg/MergePlan."""

from enum import IntEnum


class ErrorCode(IntEnum):
    """Same values as the MergePlan constants."""

    SUCCESS = 0
    INVALID_POSE = 1
    OUT_OF_STROKE = 2
    INFEASIBLE_LIMITS = 3
    INVALID_DURATION = 4
    UNKNOWN_PROFILE = 5
    INVALID_DOCKING = 6
    VERIFICATION_FAILED = 7
    NO_MEASURED_POSE = 8
    BUSY = 9
    DRIVERS_UNAVAILABLE = 10
    INTERNAL_ERROR = 99


class PlanningError(Exception):
    """A request that cannot be planned; the message names the value and the limit."""

    def __init__(self, code: ErrorCode, message: str):
        super().__init__(message)
        self.code = code
        self.message = message
