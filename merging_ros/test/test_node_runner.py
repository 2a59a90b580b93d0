"""TeardownWatch in a child process: a teardown blocked inside the watched directory ends the process with code 0
and the stacks on stderr; time spent elsewhere, or a teardown that ends, leaves it alone."""

import subprocess
import sys
import textwrap
import time
from pathlib import Path

HERE = str(Path(__file__).parent)


def run_child(directory: str, block: float) -> subprocess.CompletedProcess:
    """A child that starts a watch (limit 0.5 s) on directory, blocks block s in a function of this directory, then
    calls done() and exits 3."""
    script = textwrap.dedent(
        f"""
        import sys, time
        sys.path.insert(0, {HERE!r})
        from merging_ros.node_runner import TeardownWatch
        from test_node_runner import blocking_call
        watch = TeardownWatch("child", {directory!r}, 0.5)
        blocking_call({block})
        watch.done()
        sys.exit(3)
        """
    )
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=30)


def blocking_call(duration: float) -> None:
    """Stands for the middleware's blocked fini: a Python frame of this directory waiting."""
    deadline = time.monotonic() + duration
    while time.monotonic() < deadline:
        time.sleep(0.01)


def test_a_teardown_blocked_in_the_watched_directory_exits_zero_with_the_stacks():
    result = run_child(HERE, 20.0)
    assert result.returncode == 0, result
    assert "teardown blocked inside rclpy for 0.5 s" in result.stderr
    assert "blocking_call" in result.stderr  # the stack of the blocked thread


def test_time_spent_elsewhere_or_a_teardown_that_ends_is_left_alone():
    result = run_child("/nonexistent", 1.5)
    assert result.returncode == 3 and "teardown blocked" not in result.stderr, result
    result = run_child(HERE, 0.2)
    assert result.returncode == 3 and "teardown blocked" not in result.stderr, result
