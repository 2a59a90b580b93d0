"""The README's recipe for a full apt-installed ROS 2 Jazzy builds what it lists: its colcon command, word for
word, in a scratch workspace holding copies of the packages it names, in an environment that holds nothing of this
workspace: the ROS 2 wheels stand in for /opt/ros/jazzy (with tf2_msgs, which ros-jazzy-ros-base has and the wheels
lack, from this workspace's own build). Every console script of the built packages is then loaded from the scratch
install, every process of the cell's graph (processes.System, as the launch file builds it) is found where launch
looks for it, and every third-party module the packages import is one the recipe installs."""

import ast
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from merging_bringup.processes import System
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model

pytestmark = pytest.mark.system

ROOT = Path(__file__).resolve().parents[1]
VENV = ROOT / ".venv"
BUILD_TIMEOUT = 1200  # s: a cold colcon build of the message package and eight Python packages on a busy machine
APT_ROS = {"tf2_msgs", "launch", "launch_ros"}  # in ros-jazzy-ros-base, not among the wheels (tf2_msgs: built here)
IMPORT_TO_DISTRIBUTION = {"can": "python-can", "can_remote": "python-can-remote", "mcap_ros2": "mcap-ros2-support"}


def recipe() -> list[str]:
    """The commands of the README's full-install block, one per line, comments removed."""
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## On a full apt-installed ROS 2 Jazzy\n.*?```bash\n(.*?)```", text, re.S)
    assert block, "README: no full-install block"
    return [line.split("  #")[0].strip() for line in block.group(1).splitlines() if line.strip()]


def command(prefix: str) -> list[str]:
    (line,) = [line for line in recipe() if line.startswith(prefix)]
    return shlex.split(line)


def listed_packages() -> list[str]:
    words = command("colcon build")
    start = words.index("--base-paths") + 1
    return [w for w in words[start:] if not w.startswith("-")]


def installed_by_recipe() -> set[str]:
    """Distributions (pip) and Debian python3-* packages the recipe installs, as import-comparable names."""
    pip = {w.lower() for w in command("pip install")[2:] if not w.startswith("-")}
    apt = {w.removeprefix("python3-").lower() for w in command("sudo apt install")[3:] if w.startswith("python3-")}
    return pip | apt


def third_party_imports(packages: list[str]) -> dict[str, str]:
    """Top-level modules the packages' sources import that are neither the standard library nor a package of the
    workspace or of ROS (the wheels' ament index): module -> the first file importing it."""
    ros = {p.name for p in (VENV / "share/ament_index/resource_index/packages").iterdir()} | APT_ROS
    found: dict[str, str] = {}
    for package in packages:
        for source in sorted((ROOT / package).rglob("*.py")):
            if "test" in source.relative_to(ROOT / package).parts or source.name == "setup.py":
                continue  # tests and the build's own setuptools
            for node in ast.walk(ast.parse(source.read_text())):
                names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
                if isinstance(node, ast.ImportFrom) and node.level == 0:
                    names = [node.module]
                for name in names:
                    top = name.split(".")[0]
                    if top not in sys.stdlib_module_names and top not in ros and not (ROOT / top).is_dir():
                        found.setdefault(top, str(source.relative_to(ROOT)))
    return found


def test_the_recipe_names_every_workspace_package_the_listed_ones_depend_on():
    listed = set(listed_packages())
    workspace = {p.parent.name for p in ROOT.glob("*/package.xml")}
    for package in listed:
        manifest = (ROOT / package / "package.xml").read_text()
        needed = set(re.findall(r"<(?:depend|exec_depend|build_depend)>([\w-]+)<", manifest)) & workspace
        assert needed <= listed | APT_ROS, f"{package} depends on {sorted(needed - listed - APT_ROS)}"
    assert "merging_bringup" in listed


def test_the_recipe_installs_every_third_party_module_the_packages_import():
    installed = installed_by_recipe()
    missing = {
        module: where
        for module, where in third_party_imports(listed_packages()).items()
        if IMPORT_TO_DISTRIBUTION.get(module, module).lower().replace("_", "-") not in installed
        and module.lower() not in installed
    }
    assert not missing, f"imported but not installed by the README's recipe: {missing}"


CHECK = """
import importlib.metadata, json, sys
packages, workspace = json.loads(sys.argv[1]), sys.argv[2]
loaded = {}
for package in packages:
    try:
        distribution = importlib.metadata.distribution(package)
    except importlib.metadata.PackageNotFoundError:
        continue  # a message package: no Python distribution
    for entry in distribution.entry_points.select(group="console_scripts"):
        function = entry.load()
        loaded[entry.name] = sys.modules[function.__module__].__file__
print(json.dumps(loaded))
"""


@pytest.fixture(scope="module")
def scratch(tmp_path_factory) -> Path:
    """A workspace with copies of the listed packages, built by the README's colcon command alone."""
    workspace = tmp_path_factory.mktemp("full_install")
    for package in listed_packages():
        shutil.copytree(ROOT / package, workspace / package, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    # what the wheels need that /opt/ros/jazzy does not: the venv's Python for CMake (colcon-defaults, not the command)
    defaults = workspace / "colcon_defaults.yaml"
    defaults.write_text(
        json.dumps({"build": {"cmake-args": ["-DBUILD_TESTING=OFF", f"-DPython3_EXECUTABLE={VENV}/bin/python"]}})
    )
    script = f"""set -euo pipefail
source {VENV}/bin/activate
export AMENT_PREFIX_PATH={VENV} CMAKE_PREFIX_PATH={VENV} COLCON_DEFAULTS_FILE={defaults}
set +u; source {ROOT}/install/tf2_msgs/share/tf2_msgs/package.bash; set -u
cd {workspace}
{" ".join(shlex.quote(w) for w in command("colcon build"))} --event-handlers console_cohesion-
"""
    result = subprocess.run(
        ["bash", "-c", script], env=clean_environment(), capture_output=True, text=True, timeout=BUILD_TIMEOUT
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return workspace


def clean_environment() -> dict[str, str]:
    """Nothing of this workspace's install: no PYTHONPATH, AMENT_PREFIX_PATH or PATH entry into it."""
    keep = ("HOME", "TMPDIR", "LANG", "ROS_DOMAIN_ID")
    return {"PATH": "/usr/local/bin:/usr/bin:/bin", **{k: os.environ[k] for k in keep if k in os.environ}}


def in_scratch(workspace: Path, *arguments: str) -> subprocess.CompletedProcess:
    script = f"""set -euo pipefail
source {VENV}/bin/activate
export AMENT_PREFIX_PATH={VENV}
set +u; source {ROOT}/install/tf2_msgs/share/tf2_msgs/package.bash; source {workspace}/install/setup.bash; set -u
exec "$@"
"""
    return subprocess.run(
        ["bash", "-c", script, "scratch", *arguments], env=clean_environment(), capture_output=True, text=True
    )


def test_every_console_script_loads_from_the_scratch_install(scratch):
    packages = listed_packages()
    result = in_scratch(scratch, "python", "-c", CHECK, json.dumps(packages), str(scratch))
    assert result.returncode == 0, result.stderr[-3000:]
    loaded = json.loads(result.stdout)
    declared = set()
    for package in packages:
        setup = ROOT / package / "setup.py"
        if setup.exists():
            declared |= set(re.findall(r'"([\w-]+) = [\w.]+:main"', setup.read_text()))
    assert declared and set(loaded) == declared, sorted(declared ^ set(loaded))
    outside = {name: path for name, path in loaded.items() if not path.startswith(str(scratch / "install"))}
    assert not outside, f"loaded from outside the scratch install: {outside}"


@pytest.mark.parametrize(
    "variant",
    [{}, {"backend": "cia402"}, {"measured": True}, {"panel_port": 8080}],
    ids=["sim_backend", "cia402_backend", "measured", "panel"],
)
def test_every_process_of_the_cell_is_where_launch_looks_for_it(scratch, tmp_path, variant):
    """launch_ros's Node(package, executable) runs <prefix>/lib/<package>/<executable>: the launch file passes each
    of System's processes as its package and command[0]."""
    model = load_model(default_model_path())
    nominal = Pose(model.nominal_position, model.nominal_rotation)
    system = System(model, str(default_model_path()), nominal, tmp_path, "run", tmp_path, **variant)
    for node in system.nodes:
        executable = scratch / "install" / node.package / "lib" / node.package / node.command[0]
        assert node.package and os.access(executable, os.X_OK), f"{node.name}: no {executable}"


def test_the_launch_file_builds_its_nodes_from_the_cells_process_graph():
    """launch is not installed here: the file is parsed, and its one Node(...) is System's processes."""
    source = (ROOT / "merging_bringup/launch/cell.launch.py").read_text()
    tree = ast.parse(source)
    (function,) = [n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "generate_launch_description"]
    calls = [n for n in ast.walk(function) if isinstance(n, ast.Call) and getattr(n.func, "id", "") == "Node"]
    assert len(calls) == 1
    keywords = {k.arg: ast.unparse(k.value) for k in calls[0].keywords}
    assert keywords == {"package": "node.package", "executable": "node.command[0]", "arguments": "node.command[1:]"}
    (loop,) = [n for n in ast.walk(function) if isinstance(n, ast.comprehension)]
    assert ast.unparse(loop.iter) == "system.nodes"
    assert "System(" in source
