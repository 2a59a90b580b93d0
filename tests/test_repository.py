"""The repository keeps its promises to a reader: every test file is where pytest looks (pyproject's testpaths), and
every file and test that the README and docs/ name exists. ROS-free; reads files only."""

import re
import subprocess
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FILE = re.compile(r"(?<![\w./-])((?:[\w-]+/)*[\w-]+\.(?:py|yaml|eds|xml|sh|md|png|toml|lock))(?![\w/])")
# files that the tools write into each bag, named as what a run produces
PRODUCED = {"metadata.yaml", "report.md"}
TEST = re.compile(r"(?<![\w./-])(test_\w+)(?![\w./])")


def tracked_files() -> list[str]:
    return subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()


def documents() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def test_every_test_file_is_in_the_testpaths():
    testpaths = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]["testpaths"]
    files = [f for f in tracked_files() if Path(f).name.startswith("test_") and f.endswith(".py")]
    assert files
    outside = [f for f in files if not any(Path(f).is_relative_to(path) for path in testpaths)]
    assert not outside, f"test files pytest never collects (not under {testpaths}): {outside}"


def named_file_exists(name: str, files: set[str], basenames: set[str]) -> bool:
    """A path from the repository root, a module named as <package>/<module> (merging_core/pose.py for
    merging_core/merging_core/pose.py), or a bare file name of a tracked file."""
    if "/" not in name:
        return name in basenames or name in PRODUCED
    package, _, rest = name.partition("/")
    return name in files or f"{package}/{package}/{rest}" in files or any(f.endswith("/" + name) for f in files)


def test_every_file_and_test_the_documents_name_exists():
    files = set(tracked_files())
    basenames = {Path(f).name for f in files}
    tests = set()
    for f in files:
        if Path(f).name.startswith("test_") and f.endswith(".py"):
            tests |= set(re.findall(r"^def (test_\w+)", (ROOT / f).read_text(), re.M)) | {Path(f).stem}
    missing = []
    for document in documents():
        text = document.read_text()
        missing += [
            f"{document.name}: {name}" for name in FILE.findall(text) if not named_file_exists(name, files, basenames)
        ]
        missing += [f"{document.name}: {name}" for name in TEST.findall(text) if name not in tests]
    assert not missing, f"named in the documents but not in the repository: {sorted(set(missing))}"


README_LINES = 150  # a screen or two: the rest is in docs/


def test_the_readme_fits_on_a_screen_and_links_every_document():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= README_LINES, f"README.md: {len(readme.splitlines())} lines > {README_LINES}"
    unlinked = [d.name for d in sorted((ROOT / "docs").glob("*.md")) if f"(docs/{d.name})" not in readme]
    assert not unlinked, f"docs/ documents the README does not link: {unlinked}"


# modules without a test_<module>.py of their own, and the test that exercises them: the nodes and tools in real
# processes (system tests), the core's internals through the algorithm they serve
TESTED_ELSEWHERE = {
    "merging_axis_driver/axis_driver_node.py": "tests/test_two_processes.py",
    "merging_axis_driver/cia402_master.py": "merging_sim/test/test_emulated_drives.py",
    "merging_axis_driver/cia402_bus.py": "merging_sim/test/test_emulated_drives.py",
    "merging_axis_driver/cyclic_master.py": "merging_sim/test/test_emulated_cyclic_drives.py",
    "merging_axis_driver/drive_backends.py": "tests/test_cia402.py",
    "merging_bringup/bag_play.py": "tests/test_merge_end_to_end.py",
    "merging_bringup/bag_reader.py": "tests/test_bag_checks.py",
    "merging_bringup/bag_recover.py": "tests/test_faults.py",
    "merging_bringup/bringup.py": "tests/test_cli_input.py",
    "merging_bringup/can_log.py": "tests/test_cia402.py",
    "merging_bringup/cell_view_node.py": "tests/test_merge_end_to_end.py",
    "merging_bringup/demo.py": "tests/test_faults.py",
    "merging_bringup/merge_client.py": "tests/test_execute_action.py",
    "merging_bringup/processes.py": "tests/test_shutdown.py",
    "merging_bringup/recorder_node.py": "tests/test_merge_end_to_end.py",
    "merging_bringup/request_cli.py": "tests/test_cli_input.py",
    "merging_core/cli_arguments.py": "tests/test_cli_input.py",
    "merging_core/errors.py": "merging_core/test/test_planner.py",
    "merging_core/force_terms.py": "merging_core/test/test_envelope_scaling.py",
    "merging_core/geodesic_path.py": "merging_core/test/test_path_warp.py",
    "merging_core/merge_spec.py": "merging_core/test/test_planner.py",
    "merging_core/plan.py": "merging_core/test/test_dynamics.py",
    "merging_core/pose_fit.py": "merging_core/test/test_measured_correction.py",
    "merging_core/time_scaling.py": "merging_core/test/test_envelope_scaling.py",
    "merging_core/trajectory_interpolation.py": "merging_core/test/test_joint_trajectory.py",
    "merging_metrology/pose_estimator_node.py": "tests/test_measured_alignment.py",
    "merging_panel/panel_node.py": "tests/test_panel.py",
    "merging_panel/plan_summary.py": "tests/test_panel.py",
    "merging_panel/web_server.py": "tests/test_panel.py",
    "merging_planner_node/measured_merge.py": "tests/test_measured_alignment.py",
    "merging_planner_node/merge_action.py": "tests/test_execute_action.py",
    "merging_planner_node/merge_execution.py": "tests/test_execute_action.py",
    "merging_planner_node/plan_messages.py": "tests/test_planner_service.py",
    "merging_planner_node/planner_node.py": "tests/test_planner_service.py",
    "merging_ros/conversions.py": "merging_ros/test/test_trajectory_messages.py",
    "merging_ros/diagnostics.py": "tests/test_merge_end_to_end.py",
    "merging_ros/listener.py": "tests/test_planner_service.py",
    "merging_ros/process_signals.py": "tests/test_shutdown.py",
    "merging_ros/topics.py": "tests/test_graph_changes.py",
    "merging_sim/can_bus_host.py": "tests/test_cia402.py",
    "merging_sim/laser_tracker_node.py": "tests/test_measured_alignment.py",
    "merging_sim/part_sim_node.py": "tests/test_two_processes.py",
}


def test_every_module_has_its_own_test_or_names_the_one_that_exercises_it():
    files = set(tracked_files())
    modules = sorted(
        f"{parts[0]}/{parts[2]}"
        for parts in (Path(f).parts for f in files)
        if len(parts) == 3
        and parts[0] == parts[1]
        and parts[0].startswith("merging_")
        and parts[2].endswith(".py")
        and parts[2] != "__init__.py"
    )
    own = {m for m in modules if f"{m.split('/')[0]}/test/test_{m.split('/')[1]}" in files}
    assert not sorted(set(TESTED_ELSEWHERE) & own), "has its own test now: drop it from TESTED_ELSEWHERE"
    assert not sorted(set(TESTED_ELSEWHERE) - set(modules)), "TESTED_ELSEWHERE names modules that do not exist"
    untested = [m for m in modules if m not in own and m not in TESTED_ELSEWHERE]
    assert not untested, f"modules with neither a test_<module>.py nor an entry in TESTED_ELSEWHERE: {untested}"
    missing = sorted(test for test in TESTED_ELSEWHERE.values() if test not in files)
    assert not missing, f"TESTED_ELSEWHERE names tests that do not exist: {missing}"
