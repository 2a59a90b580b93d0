"""rosbag2's `ros2msg` schema text for a message type, built exactly as rosbag2 (Jazzy) builds it: the type's own
.msg text, then every dependency once, depth-first in sorted order, each after "\\n" + 80 '=' + "\\nMSG: pkg/Type\\n"."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

from ament_index_python.packages import get_package_share_directory

PRIMITIVES = {
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring",
}  # fmt: skip
FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
DELIMITER = "=" * 80


def _msg_path(package: str, name: str) -> Path:
    return Path(get_package_share_directory(package)) / "msg" / f"{name}.msg"


def _split(type_name: str, package: str) -> tuple[str, str]:
    parts = type_name.split("/")
    if len(parts) == 1:
        return package, parts[0]
    return parts[0], parts[-1]


def _dependencies(text: str, package: str) -> list[str]:
    """Non-primitive field types, as rosbag2 finds them (its regex over the whole text), sorted."""
    found = set()
    for match in FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type in PRIMITIVES:
            continue
        found.add(field_type if "/" in field_type else f"{package}/{field_type}")
    return sorted(found)


def schema_text(type_name: str) -> str:
    """type_name is 'pkg/msg/Type'."""
    package, name = _split(type_name, "")
    top = _msg_path(package, name).read_text()
    sections, seen = [top], set()

    def visit(text: str, owner: str) -> None:
        for dependency in _dependencies(text, owner):
            if dependency in seen:
                continue
            seen.add(dependency)
            dep_package, dep_name = _split(dependency, owner)
            dep_text = _msg_path(dep_package, dep_name).read_text()
            sections.append(f"\n{DELIMITER}\nMSG: {dependency}\n{dep_text}")
            visit(dep_text, dep_package)

    visit(top, package)
    return "".join(sections)


def message_class(type_name: str):
    """The Python class of a ROS type name such as std_msgs/msg/String (ImportError, AttributeError or ValueError
    when it is not importable)."""
    package, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)
