from dataclasses import dataclass

import pytest

from merging_core.errors import ErrorCode, PlanningError
from merging_planner_node.execution_schedule import ExecutionSchedule


@dataclass
class Execution:
    end: float  # s


def test_one_merge_at_a_time_from_its_reservation_to_its_end():
    schedule = ExecutionSchedule()
    assert not schedule.running(0.0)
    schedule.reserve(0.0)
    with pytest.raises(PlanningError, match="being planned") as refused:
        schedule.reserve(0.1)
    assert refused.value.code is ErrorCode.BUSY
    schedule.release(Execution(end=10.0))
    assert schedule.running(5.0)
    with pytest.raises(PlanningError, match=r"\(5.0 s left\); one merge at a time"):
        schedule.reserve(5.0)
    schedule.reserve(10.0)  # ended: the next one may be planned
    schedule.release(None)  # its planning failed: the previous execution stays the current one
    assert schedule.execution.end == 10.0 and not schedule.running(10.0)
    schedule.reserve(10.0)
