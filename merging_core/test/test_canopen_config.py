"""The canopen section, apart from the planning model: the shipped file's buses, and bad sections refused with
the key (also when the planning model is loaded from the same file)."""

import pytest
import yaml

from merging_core.canopen_config import Canopen, canopen_from_dict, load_canopen
from merging_core.config_fields import ConfigError
from merging_core.system_model import default_model_path, load_model


def test_the_shipped_file_describes_four_buses_of_three_distinct_drives():
    config = load_canopen(default_model_path())
    assert len(config.channels) == 4 and len(config.node_ids) == 4
    assert all(len(set(ids)) == 3 and config.master_node_id not in ids for ids in config.node_ids)
    assert canopen_from_dict({}) == Canopen()


@pytest.mark.parametrize(
    ("section", "message"),
    [
        ({"master_node_id": 0}, "canopen.master_node_id: expected a CANopen node id 1..127, got 0"),
        ({"interface": ""}, "canopen.interface: expected a non-empty name"),
        ({"heartbeat_period": -0.1}, "canopen.heartbeat_period: must be > 0"),
        ({"node_ids": [[11, 12, 127], [21, 22, 23], [31, 32, 33], [41, 42, 43]]}, "differ from the master's 127"),
    ],
)
def test_a_bad_section_is_refused_by_both_loaders(tmp_path, section, message):
    data = yaml.safe_load(default_model_path().read_text())
    data["canopen"] = section
    path = tmp_path / "cell.yaml"
    path.write_text(yaml.safe_dump(data))
    for load in (load_canopen, load_model):
        with pytest.raises(ConfigError) as error:
            load(path)
        assert message in str(error.value) and str(path) in str(error.value)
