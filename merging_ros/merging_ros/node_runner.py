"""The Jazzy main() pattern shared by every node of the project: init, spin, clean shutdown on SIGINT/SIGTERM;\nthe control loop thread of the nodes that have one."""

from __future__ import annotations

import faulthandler
import gc
import os
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import rclpy
from rclpy.executors import Executor, MultiThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from . import process_signals

UNTAKEABLE_MESSAGE = "Unable to convert call argument"  # rclpy could not convert a received message (ros2/rclpy#848)
# name prefixes of Fast DDS threads left at normal priority: the asynchronous writer, and the shared-memory
# watchdog, which cleans up after a dead participant (in every process at once, ~3 s after a kill)
NORMAL_PRIORITY_THREADS = ("dds.asyn", "dds.shm.wdog")
SPIN_TIMEOUT = 0.1  # s: a spin loop checks for shutdown at least this often
FINISH_WAIT = 10.0  # s a GracefulNode's long-running callbacks get to end after a stop signal
# s after the stop signal: a process still shutting down then writes every thread's Python stack to its log, before
# a launcher kills it at 30 s, so that a hang can be diagnosed
SHUTDOWN_REPORT = 20.0
# s the teardown may stay blocked inside rclpy (rcl's and the middleware's fini, after the node's own threads and
# files are done) before the process exits without it: Fast DDS 2.14 can deadlock deleting entities
# (eProsima/Fast-DDS#6193); the operating system reclaims what it held. A launcher escalates after 5 s too.
TEARDOWN_LIMIT = 5.0
TEARDOWN_POLL = 0.1  # s between looks at where the main thread is
RCLPY_DIRECTORY = str(Path(rclpy.__file__).parent)


class GracefulNode(Node):
    """A node with long-running callbacks (a merge's supervision): asked to finish, they end early; run_node keeps
    the executor spinning until they have, so that what they still publish (an action's result) goes out."""

    def request_finish(self) -> None:
        """Ask the long-running callbacks to end."""

    def finished(self) -> bool:
        """True when no callback of this node is running."""
        return True


class DrainingMultiThreadedExecutor(MultiThreadedExecutor):
    """rclpy 7.1's MultiThreadedExecutor.shutdown() does not wait for the callbacks already handed to its threads;
    they then trigger its destroyed guard condition or use a destroyed node ("cannot use Destroyable because
    destruction was requested"). This one waits for them first."""

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        self._executor.shutdown(wait=True)  # first, while the guard condition they trigger at their end exists
        return super().shutdown(timeout_sec)


def run_node(make_node: Callable[[], Node], args=None, make_executor: Callable[[], Executor] = EventsExecutor) -> None:
    """Spin the node until SIGINT or SIGTERM, then let its long-running callbacks finish (GracefulNode), stop the
    executor, destroy the node and shut rclpy down, in that order (exit code 0 at any moment of the process's
    life; see process_signals).

    rclpy's own signal handlers are not installed: they shut the context down under the spinning executor, whose
    next spin_once then fails to create its timeout timer. A node's destroy_node() first ends its own threads. A
    message that rclpy fails to convert is dropped and logged instead of ending the process. The objects of
    start-up are frozen out of garbage collection: a control loop must not stall on a full collection of them.
    """
    process_signals.install()
    if process_signals.stop_requested.is_set():
        process_signals.ignore_further()
        return
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = executor = None
    try:
        node = make_node()
        gc.freeze()
        executor = make_executor()
        executor.add_node(node)
        while not process_signals.stop_requested.is_set():
            spin_once(executor, node)
        faulthandler.dump_traceback_later(SHUTDOWN_REPORT)
        if isinstance(node, GracefulNode):
            node.request_finish()
            deadline = time.monotonic() + FINISH_WAIT
            while not node.finished() and time.monotonic() < deadline:
                spin_once(executor, node)
            spin_once(executor, node)  # what the finished callbacks left to publish
    finally:
        watch = TeardownWatch(node.get_name() if node is not None else "node")
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        watch.done()
        process_signals.ignore_further()


class TeardownWatch:
    """Watches the calling thread's teardown: once it has stayed inside directory (rclpy's) for limit s on end, writes a
    warning and every thread's stack to stderr and exits the process with code 0 (the stop was asked for and the
    node's own teardown has ended). Time spent in the node's own code (closing a bag) does not count."""

    def __init__(self, name: str, directory: str = RCLPY_DIRECTORY, limit: float = TEARDOWN_LIMIT):
        self.name, self.directory, self.limit = name, directory, limit
        self.thread_id = threading.get_ident()
        self._done = threading.Event()
        threading.Thread(target=self._watch, name="teardown_watch", daemon=True).start()

    def done(self) -> None:
        self._done.set()

    def _in_rclpy(self) -> bool:
        frame = sys._current_frames().get(self.thread_id)
        return frame is not None and frame.f_code.co_filename.startswith(self.directory)

    def _watch(self) -> None:
        blocked_since = None
        while not self._done.wait(TEARDOWN_POLL):
            if not self._in_rclpy():
                blocked_since = None
            elif blocked_since is None:
                blocked_since = time.monotonic()
            elif time.monotonic() - blocked_since >= self.limit:
                faulthandler.cancel_dump_traceback_later()
                sys.stderr.write(
                    f"[WARN] [{time.time():.9f}] [{self.name}]: teardown blocked inside rclpy for "
                    f"{self.limit:.1f} s (the middleware's fini): exiting without it; the stacks:\n"
                )
                faulthandler.dump_traceback(sys.stderr, all_threads=True)
                sys.stderr.flush()
                os._exit(0)


def spin_once(executor: Executor, node: Node) -> None:
    """One spin of executor, at most SPIN_TIMEOUT s; a message rclpy could not convert is logged and dropped."""
    try:
        executor.spin_once(timeout_sec=SPIN_TIMEOUT)
    except RuntimeError as error:
        if UNTAKEABLE_MESSAGE not in str(error):
            raise
        node.get_logger().error(f"dropped a received message rclpy could not convert: {error}")


def poll_until(condition: Callable[[], object], timeout: float, interval: float):
    """condition()'s last value, polled every interval s until it is truthy or timeout s have passed (falsy then).
    For waiting on what other threads' callbacks deliver."""
    deadline = time.monotonic() + timeout
    while not (value := condition()) and time.monotonic() < deadline:
        time.sleep(interval)
    return value


def set_realtime_priority(node: Node, priority: int) -> None:
    """SCHED_FIFO at priority (1-99) for every thread of the process (executor, DDS receive and event threads,
    loop) but NORMAL_PRIORITY_THREADS: Fast DDS's asynchronous writer, which flushes no topic of ours and has been
    seen busy-spinning, and its shared-memory watchdog, which cleans up after a killed participant in every process
    at once (drivers held off ~250 ms, and false stops, came ~3 s after kills while it ran at their priority); at
    FIFO priority either can starve the control core. 0 leaves the process alone. Needs root or CAP_SYS_NICE, else a
    warning."""
    if priority <= 0:
        return
    try:
        for task in os.listdir("/proc/self/task"):
            if not Path(f"/proc/self/task/{task}/comm").read_text().startswith(NORMAL_PRIORITY_THREADS):
                os.sched_setscheduler(int(task), os.SCHED_FIFO, os.sched_param(priority))
    except OSError as error:
        node.get_logger().warning(f"real-time priority {priority} not applied ({error})")


class PeriodicLoop:
    """Calls step() every period s on its own thread, on absolute deadlines (a late call does not shift the next
    ones), optionally under SCHED_FIFO at priority (1-99; needs root or CAP_SYS_NICE, else a warning). rclpy's
    executor timers jitter by a period or more in Python; a control loop gets this thread instead."""

    def __init__(self, node: Node, period: float, step: Callable[[], None], priority: int = 0):
        self.node, self.period, self.step, self.priority = node, period, step, priority
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f"{node.get_name()}_loop")
        self.overruns = 0  # steps that ended past the next one's deadline

    def start(self) -> None:
        sys.setswitchinterval(5e-4)  # s: hand the GIL to the woken loop thread quickly
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(5.0)

    def _run(self) -> None:
        set_realtime_priority(self.node, self.priority)
        deadline = time.monotonic()
        while not self._stop.is_set():
            self.step()
            deadline += self.period
            delay = deadline - time.monotonic()
            if delay < 0.0:
                self.overruns += 1
                deadline = time.monotonic()  # overrun: restart the schedule instead of bursting
            elif self._stop.wait(delay):
                break
