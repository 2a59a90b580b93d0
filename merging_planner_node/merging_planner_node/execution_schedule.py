"""One merge at a time, ROS-free: an execution is refused with BUSY while another is being planned or has not
ended (its planned end, or the end of its stop, plus a margin; MergeExecution.end). Times in s."""

from __future__ import annotations

import threading

from merging_core.errors import ErrorCode, PlanningError


class ExecutionSchedule:
    """The cell's one execution slot: reserve() before planning an execution, release() with it (or None)."""

    def __init__(self):
        self._lock = threading.Lock()
        self._planning = False
        self.execution = None  # the newest execution started (anything with .end, s)

    def running(self, now: float) -> bool:
        execution = self.execution
        return execution is not None and now < execution.end

    def reserve(self, now: float) -> None:
        """Claim the slot, or PlanningError BUSY while another merge is being planned or executing."""
        with self._lock:
            if self._planning or self.running(now):
                left = "being planned" if self._planning else f"{self.execution.end - now:.1f} s left"
                raise PlanningError(ErrorCode.BUSY, f"another merge is executing ({left}); one merge at a time")
            self._planning = True

    def release(self, execution) -> None:
        """End the reservation; execution (started) becomes the current one, None leaves the previous."""
        with self._lock:
            self._planning = False
            if execution is not None:
                self.execution = execution
