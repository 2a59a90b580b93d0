import numpy as np
import pytest
from hypothesis import given
from merging_panel.cell_drawing import LOAD_HIGH, Load, cell_drawing, load_of

from merging_core.kinematics import ball_joint_positions, inverse_kinematics
from merging_core.system_model import default_model_path, load_model
from tests.cells import cells, poses_near


@given(cells().flatmap(lambda model: poses_near(model).map(lambda pose: (model, pose))))
def test_the_drawn_ball_joints_are_where_the_axes_hold_them_on_any_cell(cell):
    """The ball joints drawn from the axis positions (axis base + axis position) are the part's ball joints R r + p,
    each inside its positioner's stroke box, for random layouts and nominal poses."""
    model, pose = cell
    axis_positions = inverse_kinematics(model, pose).reshape(4, 3)
    drawing = cell_drawing(model, list(axis_positions), None, None)
    drawn = np.array([p["ball_joint_mm"] for p in drawing["positioners"]]) * 1e-3
    np.testing.assert_allclose(drawn, ball_joint_positions(model, pose), atol=1e-9)
    for entry, joint in zip(drawing["positioners"], drawn, strict=True):
        low, high = np.array(entry["stroke_box_mm"]) * 1e-3
        assert np.all(low <= joint) and np.all(joint <= high)
        assert entry["force_n"] is None and entry["load"] is None


def test_a_positioner_without_joint_states_has_no_ball_joint_but_keeps_its_stroke_box():
    model = load_model(default_model_path())
    drawing = cell_drawing(model, [None, np.zeros(3), None, np.zeros(3)], None, None)
    assert [p["ball_joint_mm"] is None for p in drawing["positioners"]] == [True, False, True, False]
    np.testing.assert_allclose(drawing["positioners"][1]["ball_joint_mm"], model.axis_bases[1] * 1e3)
    np.testing.assert_allclose(drawing["positioners"][1]["base_mm"], model.axis_bases[1] * 1e3)


def test_each_arrow_is_the_ball_joint_force_loaded_by_its_most_loaded_axis():
    model = load_model(default_model_path())
    f_max = model.axis_limit("f_max")
    axis_forces = np.zeros(12)
    axis_forces[5] = -0.5 * f_max[5]  # positioner_2 z: half its limit
    axis_forces[7] = 0.85 * f_max[7]  # positioner_3 y: high
    axis_forces[9] = -1.2 * f_max[9]  # positioner_4 x: over
    forces = np.arange(12.0).reshape(4, 3)
    drawing = cell_drawing(model, [np.zeros(3)] * 4, forces, axis_forces)
    entries = drawing["positioners"]
    assert [p["load"] for p in entries] == ["normal", "normal", "high", "over"]
    assert [p["load_ratio"] for p in entries] == pytest.approx([0.0, 0.5, 0.85, 1.2])
    np.testing.assert_allclose(entries[2]["force_n"], [6.0, 7.0, 8.0])
    assert drawing["force_limit_n"] == pytest.approx(f_max.max())


@pytest.mark.parametrize(
    "ratio, load",
    [
        (0.0, Load.NORMAL),
        (LOAD_HIGH - 1e-9, Load.NORMAL),
        (LOAD_HIGH, Load.HIGH),
        (1.0, Load.HIGH),
        (1.0 + 1e-9, Load.OVER),
    ],
)
def test_load_levels_at_their_thresholds(ratio, load):
    assert load_of(ratio) is load
