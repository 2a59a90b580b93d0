import csv
import itertools
import json

import pytest

from merging_planner_node.plan_cli import main


def test_plan_to_csv_has_the_documented_columns(tmp_path, config_path, capsys):
    output = tmp_path / "plan.csv"
    code = main(["--config", str(config_path), "--initial", "20,-15,10,0.3,-0.2,0.25", "--output", str(output)])
    assert code == 0
    with output.open() as handle:
        rows = list(csv.reader(handle))
    header = rows[0]
    assert header[0] == "t" and len(header) == 1 + 12 * 4
    assert header[1:5] == ["positioner_1_x_pos", "positioner_1_x_vel", "positioner_1_x_acc", "positioner_1_x_force"]
    assert header[-1] == "positioner_4_z_force"
    last = [float(v) for v in rows[-1]]
    assert abs(last[1]) < 1e-12  # ends at the nominal pose
    times = [float(r[0]) for r in rows[1:]]
    assert max(b - a for a, b in itertools.pairwise(times)) <= 1e-3 + 1e-12
    z_force = float(rows[len(rows) // 2][header.index("positioner_1_z_force")])
    assert 13000.0 < z_force < 13500.0  # weight share + ram weight, positive along +z
    assert "verification passed" in capsys.readouterr().out


def test_plan_to_json_with_docking(tmp_path, config_path):
    output = tmp_path / "plan.json"
    args = ["--config", str(config_path), "--initial", "5,0,0,0,0,0", "--profile", "quintic", "--format", "json"]
    assert main([*args, "--standoff", "3", "--docking-axis", "x", "--creep-speed", "0.5", "--output", str(output)]) == 0
    document = json.loads(output.read_text())
    assert document["profile"] == "quintic" and document["docking_duration"] > 3.0 / 0.5
    assert document["verification"]["passed"] is True


@pytest.mark.parametrize(
    "args, text",
    [
        (["--initial", "200,0,0,0,0,0"], "stroke"),
        (["--initial", "1,2,3"], "expected 6 finite numbers"),
        (["--si", "--initial", "0,0,0,0,0,0,2"], "unit quaternion"),
        (["--initial", "5,0,0,0,0,0", "--duration", "0.1"], "shorter than"),
    ],
)
def test_bad_input_exits_non_zero_with_a_message(config_path, capsys, args, text):
    assert main(["--config", str(config_path), *args]) != 0
    assert text in capsys.readouterr().err


def test_bad_config_exits_non_zero(tmp_path, capsys):
    broken = tmp_path / "broken.yaml"
    broken.write_text("part: {mass: -3}\n")
    assert main(["--config", str(broken)]) == 2
    assert "part.mass" in capsys.readouterr().err


def test_negative_values_and_axes_are_taken_as_values(tmp_path):
    assert main(["--initial", "-5,0,0,0,0,0", "--docking-axis", "-x", "--standoff", "5"]) == 0


def test_the_default_target_is_the_cells_nominal_pose(tmp_path, config_path):
    """On a cell whose nominal pose is not the world origin, the default target is that pose: every axis ends at 0."""
    import yaml

    data = yaml.safe_load(config_path.read_text())
    data["nominal_pose"] = {"position": [0.01, -0.005, 0.002], "quaternion": [0.0, 0.0, 0.0087265, 0.9999619]}
    config = tmp_path / "cell.yaml"
    config.write_text(yaml.safe_dump(data))
    output = tmp_path / "plan.csv"
    assert main(["--config", str(config), "--initial", "30,-5,2,1,0,0", "--output", str(output)]) == 0
    with output.open() as handle:
        rows = list(csv.reader(handle))
    positions = [float(v) for k, v in enumerate(rows[-1]) if rows[0][k].endswith("_pos")]
    assert max(abs(v) for v in positions) < 1e-9
