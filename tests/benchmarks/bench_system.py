"""System benchmark in simulation: PlanMerge round trip, driver loop jitter, start skew of the four drivers and
recorder loss. Prints figures; asserts nothing. Run: source env.sh && python tests/benchmarks/bench_system.py"""

from __future__ import annotations

import contextlib
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from std_srvs.srv import Trigger
from trigger_peer import TRIGGER_PEER_SERVICE  # the sibling module: benchmarks run as scripts

from merging_axis_driver.axis_driver_node import PARAMETERS as DRIVER_PARAMETERS
from merging_bringup.demo import MISALIGNMENT_DEG, MISALIGNMENT_MM, merge_request
from merging_bringup.merge_client import MergeClient
from merging_bringup.processes import System
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_ros.conversions import seconds
from merging_ros.dds_environment import dds_environment
from merging_ros.topics import PLAN_EVENTS_TOPIC, SERVICE_QOS

CALLS = 50
LOOP_PERIOD = 1.0 / next(p.default for p in DRIVER_PARAMETERS if p.name == "loop_rate")  # s, the drivers' default


def stamp(header) -> float:
    return seconds(header.stamp)


def peer_loop_jitter(period: float = LOOP_PERIOD, count: int = 500) -> np.ndarray:
    """The same-run peer: a bare Python loop on absolute deadlines under SCHED_FIFO, no ROS (what the machine allows)."""
    with contextlib.suppress(OSError):
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(30))
    stamps, deadline = [], time.monotonic()
    for _ in range(count):
        stamps.append(time.monotonic())
        deadline += period
        time.sleep(max(0.0, deadline - time.monotonic()))
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    return np.abs(np.diff(stamps) - period)


def main() -> None:
    os.environ.update(dds_environment(os.environ))
    os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
    model = load_model(default_model_path())
    initial = Pose.from_xyz_angles(np.array(MISALIGNMENT_MM) * 1e-3, np.radians(MISALIGNMENT_DEG))
    root = Path(tempfile.mkdtemp(prefix="merging_bench_"))
    run = datetime.utcnow().strftime("bench_%Y%m%d_%H%M%S")
    (root / "logs").mkdir()
    system = System(model, str(default_model_path()), initial, root, run, root / "logs")
    system.start()
    peer_process = subprocess.Popen([sys.executable, str(Path(__file__).with_name("trigger_peer.py"))])
    client = MergeClient("merging_benchmark")
    try:
        client.wait_ready([p.name for p in model.positioners])
        steady = client.now()  # the drivers' loops are timed from here (their start-up is not a period)
        request = merge_request("time_optimal", 0.005, 0.002)
        request.request.execute = False
        trigger = client.node.create_client(Trigger, TRIGGER_PEER_SERVICE, qos_profile=SERVICE_QOS)
        client.wait_until(trigger.service_is_ready, 30.0, "the Trigger peer")
        # one untimed call first: the planner's first plan after its start pays one-time costs (751 ms measured)
        client.wait_for(client.plan_client.call_async(request), 30.0, "the warm-up PlanMerge answer")
        latencies, trigger_latencies = [], []
        for _ in range(CALLS):  # alternating: the peer's calls see the same machine, cell and moment
            started = time.perf_counter()
            plan = client.wait_for(client.plan_client.call_async(request), 30.0, "the PlanMerge answer").plan
            latencies.append(time.perf_counter() - started)
            assert plan.success, plan.message
            started = time.perf_counter()
            client.wait_for(trigger.call_async(Trigger.Request()), 30.0, "the Trigger answer")
            trigger_latencies.append(time.perf_counter() - started)
        burst_started = time.perf_counter()
        futures = [client.plan_client.call_async(request) for _ in range(CALLS)]
        answered = []
        for future in futures:
            future.add_done_callback(lambda _: answered.append(time.perf_counter() - burst_started))
        client.wait_until(lambda: all(f.done() for f in futures), 120.0, "the burst answers")
        burst = time.perf_counter() - burst_started
        assert all(f.result().plan.success for f in futures)
        peer = peer_loop_jitter()
        plan = client.plan_merge(merge_request("time_optimal", 0.005, 0.002))
        start = seconds(plan.start_time)
        duration = seconds(plan.duration)
        while client.now() < start + duration + 1.0:
            time.sleep(0.1)
    finally:
        client.close()
        peer_process.send_signal(signal.SIGINT)
        peer_process.wait(timeout=30)
        codes = system.stop()

    periods, first_motion, sequences, counts, planning_times = {}, {}, {}, {}, []
    with next(system.bag_directory.glob("*.mcap")).open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages():
            topic = channel.topic
            counts[topic] = counts.get(topic, 0) + 1
            if topic.endswith("/driver_status") and stamp(msg.header) >= steady:
                periods.setdefault(topic, []).append(stamp(msg.header))
                sequences.setdefault(topic, []).append(msg.sequence)
            elif topic == "/" + PLAN_EVENTS_TOPIC and not msg.request.execute:
                planning_times.append(msg.planning_time)
            elif topic == "/part/ball_joint_forces":
                sequences.setdefault(topic, []).append(msg.sequence)
            elif (
                topic.endswith("/controller_state")
                and topic not in first_motion
                and stamp(msg.header) >= start
                and np.abs(msg.reference.velocities).max() > 0.0
            ):
                first_motion[topic] = stamp(msg.header)
    jitter = np.concatenate([np.abs(np.diff(t) - LOOP_PERIOD) for t in periods.values()])
    skew = max(first_motion.values()) - min(first_motion.values())
    print(
        f"system benchmark, {len(system.nodes)} node processes on {os.cpu_count()} cores; exit codes {set(codes.values())}"
    )
    print(f"{'figure':<46}{'measured':>14}{'target':>12}")
    print(f"{'PlanMerge round trip median (ms)':<46}{statistics.median(latencies) * 1e3:>14.1f}{'<= 50':>12}")
    print(f"{'PlanMerge round trip p99 (ms)':<46}{np.percentile(latencies, 99) * 1e3:>14.1f}{'<= 100':>12}")
    print(
        f"{'  of which in the planner (planning_time) median':<46}{statistics.median(planning_times) * 1e3:>14.1f}{'':>12}"
    )
    print(
        f"{'  peer: bare Trigger round trip median (ms)':<46}{statistics.median(trigger_latencies) * 1e3:>14.1f}{'':>12}"
    )
    print(
        f"{'  peer: bare Trigger round trip p99 (ms)':<46}{np.percentile(trigger_latencies, 99) * 1e3:>14.1f}{'':>12}"
    )
    print(
        f"{'  PlanMerge / Trigger, medians':<46}"
        f"{statistics.median(latencies) / statistics.median(trigger_latencies):>14.1f}{'':>12}"
    )
    print(f"{'driver loop period jitter p99 (ms)':<46}{np.percentile(jitter, 99) * 1e3:>14.2f}{'<= 2':>12}")
    print(f"{'driver loop period jitter max (ms)':<46}{jitter.max() * 1e3:>14.2f}{'':>12}")
    print(f"{'  peer: bare FIFO sleep loop jitter p99 (ms)':<46}{np.percentile(peer, 99) * 1e3:>14.2f}{'':>12}")
    print(f"{'  peer: bare FIFO sleep loop jitter max (ms)':<46}{peer.max() * 1e3:>14.2f}{'':>12}")
    print(f"{'  driver p99 / peer p99':<46}{np.percentile(jitter, 99) / np.percentile(peer, 99):>14.2f}{'':>12}")
    print(f"{f'{CALLS} concurrent requests: all answered in (s)':<46}{burst:>14.2f}{'':>12}")
    print(f"{'  latency of one request in the burst p50 (s)':<46}{np.median(answered):>14.2f}{'':>12}")
    print(
        f"{'  per request: burst / sequential median':<46}{burst / CALLS / statistics.median(latencies):>14.2f}{'':>12}"
    )
    print(f"{'start skew of the first moving setpoints (ms)':<46}{skew * 1e3:>14.2f}{'<= 2':>12}")
    print(
        f"{'  (first setpoint after the common start, ms)':<46}{(min(first_motion.values()) - start) * 1e3:>14.2f}{'':>12}"
    )
    for topic, values in sorted(sequences.items()):
        expected = values[-1] - values[0] + 1
        print(f"{'lost on ' + topic:<46}{expected - len(values):>14d}{'0':>12}")
    print(f"bag: {system.bag_directory}")


if __name__ == "__main__":
    main()
