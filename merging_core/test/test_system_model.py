import copy

import numpy as np
import pytest
import yaml

from merging_core.system_model import ConfigError, default_model_path, load_model, model_from_dict

CONFIG = default_model_path()


def base():
    return yaml.safe_load(CONFIG.read_text())


def test_default_scenario_numbers(model):
    assert model.part_mass == 5000.0
    np.testing.assert_allclose(np.diag(model.part_inertia), [20000, 36667, 36667])
    np.testing.assert_allclose(model.ball_joints[2], [-3.0, -1.5, -2.0])
    np.testing.assert_allclose(model.axis_limit("f_max")[2::3], 30000.0)
    np.testing.assert_allclose(model.axis_limit("v_max"), 0.01)
    assert model.joint_names[0] == "positioner_1_x" and model.joint_names[-1] == "positioner_4_z"
    np.testing.assert_allclose(model.positioners[0].slider_mass_matrix, np.diag([850.0, 350.0, 100.0]))
    np.testing.assert_allclose(model.axis_bases, model.ball_joints)


@pytest.mark.parametrize(
    "edit, key",
    [
        (lambda d: d["part"].pop("mass"), "part.mass: missing"),
        (lambda d: d["part"].__setitem__("mass", -1.0), "part.mass: must be > 0"),
        (lambda d: d["part"].__setitem__("inertia", [1.0, -2.0, 3.0]), "part.inertia: must be positive definite"),
        (
            lambda d: d["axis_defaults"]["z"].__setitem__("f_max", "lots"),
            "positioners[0].axes.z.f_max: expected a number",
        ),
        (lambda d: d["axis_defaults"]["x"].__setitem__("stroke", [0.1, 0.2]), "positioners[0].axes.x.stroke"),
        (lambda d: d["positioners"].pop(), "positioners: expected a list of 4"),
        (lambda d: d["positioners"][1].__setitem__("name", "p2"), "positioners[1].name"),
        (lambda d: d["positioners"][1].__setitem__("ball_joint", [3.0, 1.5]), "positioners[1].ball_joint"),
        (lambda d: d.__setitem__("gravty", [0, 0, -9.8]), "unknown key(s) ['gravty']"),
        (
            lambda d: d["nominal_pose"].__setitem__("quaternion", [0, 0, 0, 2]),
            "nominal_pose.quaternion: quaternion must be unit",
        ),
        (lambda d: d["axis_defaults"]["y"].__setitem__("v_max", float("nan")), "v_max: must be finite"),
        (
            lambda d: d.__setitem__("supervision", {"heartbeat_timeout": 0.6}),
            "supervision: heartbeat_timeout 0.6 s + 0.25 s exceeds the shortest authority lead 0.750 s",
        ),
        (
            lambda d: d.__setitem__("canopen", {"node_ids": [[11, 12, 13], [21, 22, 21], [31, 32, 33], [41, 42, 43]]}),
            "canopen.node_ids[1]: [21, 22, 21] must be distinct",
        ),
        (
            lambda d: d.__setitem__("canopen", {"node_ids": [[11, 12, 13], [21, 22, 128], [31, 32, 33], [41, 42, 43]]}),
            "canopen.node_ids[1][2]: expected a CANopen node id 1..127, got 128",
        ),
        (lambda d: d.__setitem__("canopen", {"channels": ["can0"]}), "canopen.channels: expected 4 channel names"),
        (lambda d: d.__setitem__("canopen", {"sync_period": 0}), "canopen.sync_period: must be > 0"),
        (lambda d: d.__setitem__("canopen", {"bitrate": 1}), "canopen: unknown key(s) ['bitrate']"),
    ],
)
def test_bad_files_are_rejected_naming_the_key(edit, key):
    data = copy.deepcopy(base())
    edit(data)
    with pytest.raises(ConfigError, match=None) as error:
        model_from_dict(data)
    assert key in str(error.value)


def test_per_positioner_override():
    data = base()
    data["positioners"][1]["axes"] = {"z": {"f_max": 20000.0}}
    model = model_from_dict(data)
    assert model.axis_limit("f_max")[5] == 20000.0 and model.axis_limit("f_max")[2] == 30000.0


def test_unreadable_and_invalid_yaml(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_model(tmp_path / "missing.yaml")
    broken = tmp_path / "broken.yaml"
    broken.write_text("part: [unclosed\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_model(broken)
