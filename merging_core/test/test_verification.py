import numpy as np
import pytest

from merging_core.errors import ErrorCode, PlanningError
from merging_core.planner import MergeSpec, plan_merge
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_core.verification import check_stroke_with_offset

MODEL = load_model(default_model_path())


def test_a_plan_shifted_by_the_axes_offset_out_of_a_stroke_is_refused_naming_the_axis():
    """A measured merge plans from where the axes are: their offset from the planning model shifts every axis's
    travel, and the shifted travel must stay within the stroke."""
    verified = plan_merge(
        MODEL, MergeSpec(Pose.from_xyz_angles(np.array([0.02, 0.0, 0.0]), np.zeros(3)), Pose.identity())
    )
    check_stroke_with_offset(MODEL, verified, np.zeros(12))
    offset = np.zeros(12)
    top = verified.report.peaks.max_position[5]
    offset[5] = MODEL.axis_limit("stroke_max")[5] - top + 1e-4  # positioner_2_z 0.1 mm beyond its top
    with pytest.raises(PlanningError) as refused:
        check_stroke_with_offset(MODEL, verified, offset)
    assert refused.value.code is ErrorCode.OUT_OF_STROKE
    assert (
        "positioner_2_z would reach 100.100 mm" in refused.value.message
        and "above its stroke limit 100.000 mm" in refused.value.message
    )
