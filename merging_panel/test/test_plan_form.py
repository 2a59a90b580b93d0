import numpy as np
import pytest
from merging_panel.plan_form import FormError, field_of, parse_form

from merging_core.errors import ErrorCode

DEFAULTS = {"start": "measured", "target": "0,0,0,0,0,0", "profile": "time_optimal", "duration": "0",
            "standoff": "0", "docking_axis": "x", "creep_speed": "1"}  # fmt: skip


def test_the_default_form_is_a_single_phase_merge_from_the_measured_pose():
    form = parse_form(DEFAULTS)
    assert form.initial is None and form.standoff == 0.0 and form.profile == "time_optimal"
    np.testing.assert_allclose(form.target.position, 0.0)


def test_docking_fields_are_converted_to_si():
    form = parse_form({**DEFAULTS, "standoff": "5", "docking_axis": "-x", "creep_speed": "2", "duration": "8"})
    assert form.standoff == pytest.approx(5e-3) and form.creep_speed == pytest.approx(2e-3)
    np.testing.assert_allclose(form.docking_axis, [-1.0, 0.0, 0.0])
    assert form.duration == 8.0
    assert "docking 5 mm along -1,0,0 at 2 mm/s" in form.describe()


@pytest.mark.parametrize(
    "field, value, text",
    [
        ("target", "1,2,3", "target: expected 6 finite numbers"),
        ("start", "1,2,3,4,5,nan", "start: expected 6 finite numbers"),
        ("duration", "-1", "duration: expected a finite number >= 0, got '-1'"),
        ("standoff", "five", "standoff: expected a number, got 'five'"),
        ("profile", "fastest", "profile: expected one of"),
        ("docking_axis", "1,0", "docking axis: expected 3 components"),
    ],
)
def test_a_bad_field_is_named_with_its_value(field, value, text):
    with pytest.raises(FormError) as raised:
        parse_form({**DEFAULTS, field: value})
    assert raised.value.field == field and text in raised.value.message


def test_the_form_reads_rx_ry_rz_and_shows_them_back():
    """The panel's convention is the command lines': a 0.3 deg rotation about x is 0,0,0,0.3,0,0."""
    form = parse_form({**DEFAULTS, "target": "1,2,3,0.3,0,0"})
    np.testing.assert_allclose(form.target.rotation.as_rotvec(), [np.radians(0.3), 0.0, 0.0], atol=1e-15)
    assert "target 1,2,3,0.3,0,0 (X,Y,Z mm,RX,RY,RZ deg)" in form.describe()


@pytest.mark.parametrize(
    "code, message, field",
    [
        (ErrorCode.OUT_OF_STROKE, "positioner_1_x leaves its stroke", "target"),
        (ErrorCode.INVALID_POSE, "initial_pose.orientation must be a unit quaternion", "start"),
        (ErrorCode.INVALID_POSE, "target_pose.position must be 3 finite numbers", "target"),
        (ErrorCode.INVALID_DOCKING, "creep speed", "standoff"),
        (ErrorCode.BUSY, "another merge is running", "form"),
    ],
)
def test_a_refusal_is_shown_at_the_field_it_concerns(code, message, field):
    assert field_of(code, message) == field
