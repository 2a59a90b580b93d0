"""The system benchmark's same-run peer for the PlanMerge round trip: a node that answers std_srvs/Trigger at once,
on the planner's executor and service QoS, in its own process. Run by bench_system.py."""

from __future__ import annotations

from rclpy.node import Node
from std_srvs.srv import Trigger

from merging_ros.node_runner import DrainingMultiThreadedExecutor, run_node
from merging_ros.topics import SERVICE_QOS

TRIGGER_PEER_SERVICE = "/benchmark/trigger"


class TriggerPeerNode(Node):
    """Answers every Trigger with success and nothing else: the round trip's floor on this machine."""

    def __init__(self):
        super().__init__("trigger_peer")
        self.create_service(Trigger, TRIGGER_PEER_SERVICE, self._on_trigger, qos_profile=SERVICE_QOS)

    def _on_trigger(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        response.success = True
        return response


def main(args=None):
    run_node(TriggerPeerNode, args, lambda: DrainingMultiThreadedExecutor(num_threads=3))


if __name__ == "__main__":
    main()
