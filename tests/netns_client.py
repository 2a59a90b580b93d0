"""The operator's side of tests/test_across_hosts.py, run on the planner's host: how long until the whole cell was
discovered, the PlanMerge round trip (planning only), and one merge through /execute_merge from the measured pose
to the nominal pose. Prints one JSON line. Run: python -m tests.netns_client"""

from __future__ import annotations

import json
import statistics
import time

from merging_bringup.demo import merge_request
from merging_bringup.merge_client import MergeClient
from merging_core.pose import Pose
from merging_core.system_model import default_model_path, load_model
from merging_interfaces.action import ExecuteMerge
from merging_ros.conversions import pose_to_msg

CALLS = 20


def main() -> None:
    model = load_model(default_model_path())
    started = time.monotonic()
    client = MergeClient("netns_operator")
    try:
        client.wait_ready([p.name for p in model.positioners], timeout=60.0)
        discovery = time.monotonic() - started
        request = merge_request("time_optimal", 0.005, 0.002)
        request.request.execute = False
        round_trips = []
        for _ in range(CALLS):
            sent = time.perf_counter()
            assert client.plan_merge(request).success
            round_trips.append(time.perf_counter() - sent)
        goal = ExecuteMerge.Goal(request=merge_request("time_optimal", 0.005, 0.002).request)
        goal.request.target_pose = pose_to_msg(Pose(model.nominal_position, model.nominal_rotation))
        _, result = client.start_merge(goal)
        client.wait_until(result.done, 60.0, "the merge's result")
        outcome = result.result().result
        print(
            json.dumps(
                {
                    "discovery_s": discovery,
                    "plan_round_trip_median_s": statistics.median(round_trips),
                    "plan_round_trip_max_s": max(round_trips),
                    "error_code": outcome.error_code,
                    "error_string": outcome.error_string,
                    "position_error_m": outcome.position_error,
                    "peak_internal_force_n": outcome.peak_internal_force,
                }
            )
        )
    finally:
        client.close()


if __name__ == "__main__":
    main()
