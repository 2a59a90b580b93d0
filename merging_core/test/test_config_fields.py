"""The YAML readers: each declared setting is checked as declared, unknown keys are refused naming the allowed
ones, and every setting of the cell's sections carries a unit and a description."""

import dataclasses

import pytest

from merging_core.canopen_config import Canopen
from merging_core.config_fields import ConfigError, read_settings, setting, settings_of
from merging_core.system_model import Metrology, Supervision


@dataclasses.dataclass(frozen=True)
class Section:
    length: float = setting(1.0, "m", "a length")
    margin: float = setting(0.0, "m", "a margin", "nonnegative")
    count: int = setting(2, "", "a count", "count")
    label: str = setting("x", "", "a label", "name")


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"length": 0.0}, "section.length: must be > 0, got 0.0"),
        ({"length": "1"}, "section.length: expected a number, got '1'"),
        ({"length": float("nan")}, "section.length: must be finite"),
        ({"margin": -1e-3}, "section.margin: must be >= 0, got -0.001"),
        ({"count": 0}, "section.count: expected an integer >= 1, got 0"),
        ({"count": 2.5}, "section.count: expected an integer >= 1, got 2.5"),
        ({"label": ""}, "section.label: expected a non-empty name, got ''"),
        ({"width": 1.0}, "section: unknown key(s) ['width']; allowed: ['length', 'margin', 'count', 'label', 'extra']"),
    ],
)
def test_a_bad_value_is_refused_naming_the_key_and_the_value(fields, message):
    with pytest.raises(ConfigError) as error:
        read_settings(Section, fields, "section", ("extra",))
    assert message in str(error.value)


def test_present_settings_are_read_and_absent_ones_left_to_their_defaults():
    values = read_settings(Section, {"length": 2, "count": 3, "extra": []}, "section", ("extra",))
    assert values == {"length": 2.0, "count": 3}
    assert Section(**values) == Section(length=2.0, count=3)


@pytest.mark.parametrize("section", [Supervision, Metrology, Canopen])
def test_every_setting_of_the_cell_declares_its_unit_and_description(section):
    declared = settings_of(section)
    assert declared
    for field in declared:
        assert isinstance(field.metadata["unit"], str) and field.metadata["description"], field.name
