"""--inject: what each entry means, which ones stop the merge, and the simulated cell's faults they become (read
back by the cell's own parser)."""

import pytest

from merging_bringup.injection import Injection, drive_faults, parse_injection
from merging_core.system_model import default_model_path, load_model
from merging_sim.sim_faults import parse_sim_fault

MODEL = load_model(default_model_path())
JOINTS = MODEL.joint_names
POSITIONERS = [p.name for p in MODEL.positioners]
PROCESSES = ["planner", "part_sim", "recorder", *(f"driver_{name}" for name in POSITIONERS)]


def parse(text: str) -> Injection:
    return parse_injection(text, JOINTS, PROCESSES, POSITIONERS)


@pytest.mark.parametrize(
    ("text", "stops"),
    [
        ("stall:positioner_2_z@4s", True),
        ("kill:driver_positioner_2@3s", True),
        ("kill:planner@3s", False),
        ("silence:part_sim@3s", True),
        ("pause:driver_positioner_2@3s:0.1s", False),
        ("pause:driver_positioner_2@3s:0.5s", True),
        ("bus_silence:positioner_2@3s", True),
    ],
)
def test_an_entry_stops_the_merge_when_the_cell_cannot_go_on(text, stops):
    assert parse(text).stops_the_merge(MODEL.supervision.heartbeat_timeout) is stops


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("stall:positioner_2@4s", "stall needs one of"),
        ("kill:positioner_2_z@4s", "kill needs one of"),
        ("pause:planner@3s", "a pause, and only a pause, takes a duration"),
        ("kill:planner@3s:1s", "a pause, and only a pause, takes a duration"),
        ("explode:planner@3s", "expected <stall|lag|drive_fault|kill|silence|drive_heartbeat|bus_silence>"),
    ],
)
def test_a_bad_entry_is_refused_naming_it(text, message):
    with pytest.raises(ValueError) as error:
        parse(text)
    assert repr(text) in str(error.value) and message in str(error.value)


def test_the_drive_faults_handed_to_the_simulated_cell_read_back_as_the_same_faults():
    injections = [
        parse(text) for text in ("stall:positioner_2_z@4s", "kill:planner@3s", "drive_heartbeat:positioner_1@2s")
    ]
    faults = [parse_sim_fault(text, JOINTS) for text in drive_faults(injections)]
    assert [(f.kind, f.positioner, f.axis, f.time) for f in faults] == [
        ("stall", 1, 2, 4.0),
        ("drive_heartbeat", 0, None, 2.0),
    ]
