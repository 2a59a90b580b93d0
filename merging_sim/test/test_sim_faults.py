"""The simulated cell's fault parameter: axis faults name a joint, bus faults a positioner; anything else is
refused naming the text and what is allowed."""

import pytest

from merging_core.system_model import default_model_path, load_model
from merging_sim.sim_faults import SimFault, parse_sim_fault

JOINTS = load_model(default_model_path()).joint_names


@pytest.mark.parametrize(
    ("text", "fault"),
    [
        ("stall:positioner_2_z@4s", SimFault("stall:positioner_2_z@4s", "stall", 1, 2, 4.0)),
        ("lag:positioner_3_x@2.5", SimFault("lag:positioner_3_x@2.5", "lag", 2, 0, 2.5)),
        ("bus_silence:positioner_4@3s", SimFault("bus_silence:positioner_4@3s", "bus_silence", 3, None, 3.0)),
    ],
)
def test_a_fault_names_its_axis_or_positioner_and_its_time(text, fault):
    assert parse_sim_fault(text, JOINTS) == fault


@pytest.mark.parametrize(
    "text", ["stall:positioner_2@4s", "bus_silence:positioner_2_z@4s", "melt:positioner_1_x@1s", "stall:positioner_1_x"]
)
def test_anything_else_is_refused_naming_it_and_what_is_allowed(text):
    with pytest.raises(ValueError) as error:
        parse_sim_fault(text, JOINTS)
    assert repr(text) in str(error.value) and "expected stall|lag|drive_fault:<joint>@<seconds>" in str(error.value)
