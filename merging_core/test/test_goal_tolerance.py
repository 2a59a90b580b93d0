import math

import pytest

from merging_core.goal_tolerance import ORIENTATION_TOLERANCE, POSITION_TOLERANCE, GoalTolerance


def test_zero_takes_the_default_and_the_tolerance_decides():
    tolerance = GoalTolerance.requested(0.0, 0.0)
    assert (tolerance.position, tolerance.orientation) == (POSITION_TOLERANCE, ORIENTATION_TOLERANCE)
    assert tolerance.label() == "0.1 mm / 0.001 deg"
    assert tolerance.holds(1e-4, math.radians(0.001)) and not tolerance.holds(1.01e-4, 0.0)
    assert not tolerance.holds(0.0, math.radians(0.00101))
    assert GoalTolerance.requested(5e-4, 0.0).holds(4e-4, 0.0)


@pytest.mark.parametrize("position, orientation", [(-1e-4, 0.0), (0.0, -1.0), (math.nan, 0.0), (0.0, math.inf)])
def test_bad_tolerances_are_refused_naming_the_value(position, orientation):
    with pytest.raises(ValueError, match=r"goal_(position|orientation)_tolerance = "):
        GoalTolerance.requested(position, orientation)
