"""Soak: repeated merges on the running simulated cell, back and forth between two poses through /execute_merge.
Prints per-merge planning round trip and every process's memory, first, middle and last, the false stops, and
from the recorded bag the longest silence any driver saw while following and the movement authority's lead; with
the cia402 backend also each CAN bus's frame rate and the CPU of each process; asserts nothing.
Run: source env.sh && python tests/benchmarks/bench_soak.py [merges] [sim|cia402]"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

import numpy as np
import psutil

from merging_bringup.bag_reader import read_recording
from merging_bringup.can_log import read_can_logs
from merging_bringup.demo import merge_request
from merging_bringup.merge_client import MergeClient
from merging_bringup.processes import System
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_interfaces.action import ExecuteMerge
from merging_ros.dds_environment import dds_environment


def memory(system: System) -> dict[str, float]:
    return {node.name: psutil.Process(node.process.pid).memory_info().rss / 2**20 for node in system.nodes}


def main() -> None:
    merges = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    backend = sys.argv[2] if len(sys.argv) > 2 else "sim"
    os.environ.update(dds_environment(os.environ))
    os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
    model = load_model(default_model_path())
    root = Path(tempfile.mkdtemp(prefix="merging_soak_"))
    system = System(
        model,
        str(default_model_path()),
        Pose.identity(),
        root,
        datetime.utcnow().strftime("soak_%H%M%S"),
        root,
        backend=backend,
    )
    system.start()
    processes = {node.name: psutil.Process(node.process.pid) for node in system.nodes}
    client = MergeClient("merging_soak")
    rows, first = [], None
    try:
        client.wait_ready([p.name for p in model.positioners])
        client.wait_until(lambda: client.execute_client.server_is_ready(), 30.0, "/execute_merge")
        time.sleep(1.0)
        first = memory(system)
        for process in processes.values():
            process.cpu_percent(None)
        cpu_started = time.perf_counter()
        for k in range(merges):
            merge = merge_request("time_optimal", 0.0, 0.0).request
            merge.target_pose.position.x = 0.01 if k % 2 == 0 else 0.0
            started = time.perf_counter()
            goal = client.send_goal(ExecuteMerge.Goal(request=merge))
            client.wait_until(goal.done, 30.0, "goal acceptance")
            accepted = time.perf_counter() - started
            result = client.on_spin_thread(goal.result().get_result_async)
            client.wait_until(result.done, 60.0, "the result")
            outcome = result.result().result
            rows.append((k, accepted, outcome.error_code, outcome.position_error, sum(memory(system).values())))
            if k == merges // 2:
                middle = memory(system)
            print(f"merge {k:3d}: accepted in {accepted * 1e3:6.1f} ms, result {outcome.error_code}, "
                  f"error {outcome.position_error * 1e3:.4f} mm, total RSS {rows[-1][4]:.1f} MiB")  # fmt: skip
        last = memory(system)
        cpu = {name: process.cpu_percent(None) for name, process in processes.items()}
        cpu_span = time.perf_counter() - cpu_started
    finally:
        client.close()
        codes = system.stop()
    print(f"backend {backend}; exit codes {set(codes.values())}")
    print(
        f"CPU over the {cpu_span:.0f} s of merges, % of one core: " + ", ".join(f"{n} {c:.0f}" for n, c in cpu.items())
    )
    print(f"{'process':<24}{'RSS first MiB':>14}{'RSS middle MiB':>16}{'RSS last MiB':>14}")
    for name in first:
        print(f"{name:<24}{first[name]:>14.1f}{middle[name]:>16.1f}{last[name]:>14.1f}")
    accepted = np.array([r[1] for r in rows])
    half = len(accepted) // 2
    print(f"goal acceptance (plan + publish) median first half {np.median(accepted[:half]) * 1e3:.1f} ms, "
          f"second half {np.median(accepted[half:]) * 1e3:.1f} ms; failures {sum(r[2] != 0 for r in rows)}")  # fmt: skip
    stops = sum(r[2] == ExecuteMerge.Result.STOPPED for r in rows)
    recording = read_recording(system.bag_directory)
    silence = max(max(values) for values in recording.following_silence.values())
    leads = np.concatenate([np.array(values) for values in recording.authority_lead.values()])
    print(f"false stops {stops} of {len(rows)} merges; longest driver silence while following {silence * 1e3:.1f} ms "
          f"(timeout {model.supervision.heartbeat_timeout * 1e3:.0f} ms); authority lead {leads.min() * 1e3:.0f}-"
          f"{leads.max() * 1e3:.0f} ms")  # fmt: skip
    for bus in read_can_logs(system.bag_directory):
        print(f"CAN {bus.name}: {bus.frames} frames, {bus.frame_rate:.0f} frames/s, {bus.syncs} SYNC (longest gap "
              f"{bus.longest_sync_gap * 1e3:.0f} ms), {sum(bus.pdos.values())} PDO, emergencies {len(bus.emergencies)}")  # fmt: skip


if __name__ == "__main__":
    main()
