"""Bad input to every command-line tool: a clear error naming the value or the file and the problem, a non-zero
exit, and nothing written (no bag, no report, no recovered file). The console scripts run as an operator runs them;
no ROS graph is reached (each refuses before it would start a node). The MCAP files are written here by
mcap-ros2-support's own writer, then truncated or corrupted."""

import subprocess
from pathlib import Path

import pytest
from mcap_ros2.writer import Writer

TIMEOUT = 120  # s: a console script's start (imports) on a busy machine


def run(*command: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(list(command), capture_output=True, text=True, timeout=TIMEOUT, cwd=cwd)


def contents(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


@pytest.mark.parametrize("tool", ["merging-plan", "merging-request"])
@pytest.mark.parametrize(
    "option, value, message",
    [
        ("--target", "1,2,3", "--target: expected 6 finite numbers X,Y,Z mm,RX,RY,RZ deg, got '1,2,3'"),
        ("--initial", "1,2,3,4,5,6,7", "--initial: expected 6 finite numbers X,Y,Z mm,RX,RY,RZ deg, got '1,2,3,4,5,6,7'"),
        ("--initial", "20,-15,10,nan,0,0", "--initial: expected 6 finite numbers X,Y,Z mm,RX,RY,RZ deg, got '20,-15,10,nan,0,0'"),
        ("--target", "0,0,0,0,0,inf", "got '0,0,0,0,0,inf'"),
    ],
)  # fmt: skip
def test_a_pose_that_is_not_six_finite_numbers_is_refused_naming_it(tmp_path, tool, option, value, message):
    output = ["--output", str(tmp_path / "plan.csv")] if tool == "merging-plan" else []
    result = run(tool, option, value, *output, cwd=tmp_path)
    assert result.returncode != 0 and message in result.stderr, result.stdout + result.stderr
    assert contents(tmp_path) == []


def test_a_zxz_pose_is_named_in_its_own_convention(tmp_path):
    result = run("merging-plan", "--angles", "zxz", "--target", "1,2", cwd=tmp_path)
    assert result.returncode != 0 and "X,Y,Z mm,PSI,THETA,PHI deg, got '1,2'" in result.stderr, result.stderr


def test_a_bad_initial_part_pose_starts_no_cell(tmp_path):
    result = run("merging-bringup", "--part-pose", "1,2,3,x,0,0", "--bags", str(tmp_path / "bags"), cwd=tmp_path)
    assert result.returncode == 2 and "--part-pose: expected 6 finite numbers" in result.stderr, result.stderr
    assert contents(tmp_path) == []


@pytest.mark.parametrize(
    "fault, message",
    [
        ("jam:positioner_1_x@3s", "--inject 'jam:positioner_1_x@3s': expected <stall|lag"),
        ("stall:positioner_9_x@3s", "stall needs one of ['positioner_1_x'"),
        ("kill:driver_positioner_7@3s", "kill needs one of ['recorder', 'part_sim', 'planner'"),
        ("stall:positioner_1_x@soon", "--inject 'stall:positioner_1_x@soon': expected"),
        ("bus_silence:positioner_2@3s", "--inject bus_silence:positioner_2 needs --backend cia402"),
    ],
)
def test_an_unknown_fault_or_target_is_refused_before_anything_starts(tmp_path, fault, message):
    result = run("merging-demo", "--bags", str(tmp_path / "bags"), "--inject", fault, cwd=tmp_path)
    assert result.returncode == 2 and message in result.stderr, result.stderr
    assert contents(tmp_path) == []


@pytest.fixture
def bags(tmp_path) -> Path:
    """Bags that no tool may accept, each a directory with its <name>_0.mcap: missing, not MCAP, truncated (a
    recorder killed mid-chunk), corrupted inside a chunk (its CRC), corrupted in the summary."""
    good = tmp_path / "good.mcap"
    with good.open("wb") as stream:
        writer = Writer(stream)
        schema = writer.register_msgdef("std_msgs/msg/String", "string data")
        for k in range(2000):
            writer.write_message("/chatter", schema, {"data": f"message {k} " * 20}, log_time=k * 1_000_000)
        writer.finish()
    data = good.read_bytes()
    good.unlink()

    def bag(name: str, content: bytes) -> None:
        (tmp_path / name).mkdir()
        (tmp_path / name / f"{name}_0.mcap").write_bytes(content)

    bag("not_mcap", b"this is a text file\n" * 10)
    bag("truncated", data[: len(data) // 2])
    inside = bytearray(data)
    inside[len(data) // 3 : len(data) // 3 + 200] = bytes(
        b ^ 0xFF for b in inside[len(data) // 3 : len(data) // 3 + 200]
    )
    bag("corrupted", bytes(inside))
    summary = bytearray(data)
    summary[-300:-8] = bytes(b ^ 0x5A for b in summary[-300:-8])
    bag("corrupted_summary", bytes(summary))
    return tmp_path


PROBLEMS = {
    "missing": "no such bag",
    "not_mcap": "not an MCAP file (it starts with b'this is ",
    "truncated": "truncated, it has no footer",
    "corrupted": "corrupted, unreadable as MCAP (crc validation failed",
    "corrupted_summary": "corrupted, unreadable as MCAP",
}


@pytest.mark.parametrize("tool", ["merging-report", "merging-bag-play"])
@pytest.mark.parametrize("name", sorted(PROBLEMS))
def test_a_bad_bag_is_refused_naming_the_file_and_the_problem(bags, tool, name):
    before = contents(bags)
    result = run(tool, name, cwd=bags)
    named = name if name == "missing" else f"{name}/{name}_0.mcap"
    assert result.returncode == 2, result.stdout + result.stderr
    assert f"{tool}: {named}: {PROBLEMS[name]}" in result.stderr, result.stderr
    assert "Traceback" not in result.stderr
    assert contents(bags) == before  # no report, no plot


@pytest.mark.parametrize("name, problem", [("missing", "no missing_0.mcap in it"), ("not_mcap", "not an MCAP file")])
def test_a_bag_that_is_not_a_recording_is_not_recovered(bags, name, problem):
    before = contents(bags)
    result = run("merging-bag-recover", name, cwd=bags)
    assert result.returncode == 2 and problem in result.stderr and "nothing written" in result.stderr, result.stderr
    assert contents(bags) == before


def test_a_truncated_bag_is_recovered_and_then_read_by_every_tool(bags):
    """The counterpart: what the refusal points to works (everything up to its last complete chunk: here none)."""
    result = run("merging-bag-recover", "truncated", cwd=bags)
    assert result.returncode == 0, result.stderr
    assert (bags / "truncated" / "truncated_0.mcap.truncated").exists()
    assert run("merging-report", "truncated", cwd=bags).returncode == 0
