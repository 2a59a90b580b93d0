"""merging_core is ROS-free: every module imports in an interpreter where rclpy, ament_index_python, the message
packages and the other merging packages cannot be imported."""

import subprocess
import sys

BLOCKED = (
    "rclpy",
    "rcl_interfaces",
    "ament_index_python",
    "rosidl_runtime_py",
    "builtin_interfaces",
    "geometry_msgs",
    "trajectory_msgs",
    "merging_interfaces",
    "merging_ros",
    "merging_planner_node",
    "merging_axis_driver",
    "merging_sim",
    "merging_bringup",
)

PROBE = f"""
import importlib, importlib.abc, pkgutil, sys

class Refuse(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {BLOCKED!r}:
            raise ImportError(f"{{name}} is blocked: merging_core must not need it")
        return None

sys.meta_path.insert(0, Refuse())
import merging_core
names = [m.name for m in pkgutil.walk_packages(merging_core.__path__, "merging_core.")]
for name in names:
    importlib.import_module(name)
from merging_core.system_model import default_model_path, load_model
load_model(default_model_path())
print(len(names))
"""


def test_every_core_module_imports_without_ros():
    result = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert int(result.stdout) >= 15, result.stdout  # the probe walked the whole package


def test_the_probe_refuses_ros():
    """The blocker itself works: importing rclpy under it fails."""
    probe = PROBE.replace("import merging_core\n", "import rclpy\nimport merging_core\n")
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert result.returncode != 0 and "rclpy is blocked" in result.stderr
