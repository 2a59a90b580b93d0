"""Reading the cell's YAML: the checks every key gets, and sections declared once as dataclasses whose fields carry
their unit, their check and a description (setting()), ROS-free. Errors name the key and the value."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import yaml


class ConfigError(ValueError):
    """A system file that is malformed or inconsistent; the message names the key."""


def setting(default, unit: str, description: str, check: str = "positive"):
    """A dataclass field that is a YAML key: its default, unit ("" for none), description and check: "positive"
    (> 0), "nonnegative" (>= 0), "count" (an integer >= 1) or "name" (a non-empty string)."""
    return dataclasses.field(default=default, metadata={"unit": unit, "description": description, "check": check})


def number(value, key: str, *, positive: bool = False, nonnegative: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{key}: expected a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(f"{key}: must be finite, got {value}")
    if positive and value <= 0.0:
        raise ConfigError(f"{key}: must be > 0, got {value}")
    if nonnegative and value < 0.0:
        raise ConfigError(f"{key}: must be >= 0, got {value}")
    return value


def vector(value, key: str, size: int) -> np.ndarray:
    if not isinstance(value, list | tuple) or len(value) != size:
        raise ConfigError(f"{key}: expected a list of {size} numbers, got {value!r}")
    return np.array([number(v, f"{key}[{i}]") for i, v in enumerate(value)])


def mapping(value, key: str) -> dict:
    if not isinstance(value, dict):
        raise ConfigError(f"{key}: expected a mapping, got {value!r}")
    return value


def require(fields: dict, name: str, key: str):
    if name not in fields:
        raise ConfigError(f"{key}.{name}: missing")
    return fields[name]


def reject_unknown(fields: dict, allowed: tuple[str, ...], key: str) -> None:
    unknown = sorted(set(fields) - set(allowed))
    if unknown:
        raise ConfigError(f"{key}: unknown key(s) {unknown}; allowed: {list(allowed)}")


def settings_of(cls) -> tuple[dataclasses.Field, ...]:
    """The fields of dataclass cls declared with setting()."""
    return tuple(field for field in dataclasses.fields(cls) if "check" in field.metadata)


def read_settings(cls, fields: dict, key: str, allowed: tuple[str, ...] = ()) -> dict:
    """The values of cls's settings present in fields (YAML section key), each checked; unknown keys (other than
    allowed, which the caller reads) refused."""
    declared = settings_of(cls)
    reject_unknown(fields, (*(field.name for field in declared), *allowed), key)
    values = {}
    for field in declared:
        if field.name not in fields:
            continue
        value, check, name = fields[field.name], field.metadata["check"], f"{key}.{field.name}"
        if check == "name":
            if not isinstance(value, str) or not value:
                raise ConfigError(f"{name}: expected a non-empty name, got {value!r}")
            values[field.name] = value
        elif check == "count":
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"{name}: expected an integer >= 1, got {value!r}")
            values[field.name] = value
        else:
            values[field.name] = number(value, name, positive=check == "positive", nonnegative=check == "nonnegative")
    return values


def load_section(path: str | Path, read: Callable[[dict], object]):
    """read(the parsed system YAML file); ConfigError naming the file, and the key read names."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as error:
        raise ConfigError(f"{path}: cannot read ({error.strerror})") from error
    except yaml.YAMLError as error:
        raise ConfigError(f"{path}: not valid YAML ({error})") from error
    try:
        return read(data)
    except ConfigError as error:
        raise ConfigError(f"{path}: {error}") from error
