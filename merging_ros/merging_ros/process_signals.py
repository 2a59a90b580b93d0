"""Graceful stop of a node process on SIGINT/SIGTERM at any moment, ROS-free (standard library only).

install() replaces the default handlers (and rclpy's, which shut the context down under a spinning executor) by
one that only sets stop_requested; the process then leaves its spin loop, destroys its node and shuts rclpy down
in order. Launchers start node processes with SIGINT/SIGTERM blocked (prepare_node_process), so that a signal sent
while the interpreter is still importing stays pending until install() unblocks it instead of raising there.
"""

from __future__ import annotations

import ctypes
import signal
import threading

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
PR_SET_PDEATHSIG = 1  # linux/prctl.h
stop_requested = threading.Event()


def _request_stop(signum, frame) -> None:
    stop_requested.set()


def install() -> None:
    """Route SIGINT/SIGTERM to stop_requested and deliver any that arrived while they were blocked."""
    for signum in STOP_SIGNALS:
        signal.signal(signum, _request_stop)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)


def ignore_further() -> None:
    """Once the node is shut down: later SIGINT/SIGTERM are ignored. Python restores the default handlers of the
    ones it installed while finalizing, and an impatient second Ctrl-C would then kill the process (exit -2)."""
    for signum in STOP_SIGNALS:
        signal.signal(signum, signal.SIG_IGN)


def prepare_node_process() -> None:
    """For a launcher's preexec_fn: the child starts with SIGINT/SIGTERM pending instead of delivered, and gets
    SIGTERM when the launching thread ends, so that no node outlives a launcher that was killed (an orphaned node
    keeps publishing to a later cell on the same domain and takes its CPU)."""
    signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
