"""merging-bringup: start every node of the simulated cell as its own process, wait until all are ready, run until
Ctrl-C, then stop them cleanly (exit code 0 for each). Use merging-request from another shell to merge."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
from datetime import datetime
from pathlib import Path

import numpy as np

from merging_core.cli_arguments import add_pose_format_options, attach_signed_values, pose_reader
from merging_core.errors import PlanningError
from merging_core.human_pose import fields
from merging_core.system_model import default_model_path, load_model
from merging_panel import DEFAULT_PORT as PANEL_PORT
from merging_ros.dds_environment import dds_environment

from .merge_client import MergeClient
from .processes import System


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="merging-bringup", description=__doc__)
    parser.add_argument("--config", default=str(default_model_path()), help="system YAML")
    parser.add_argument("--part-pose", default="20,-15,10,0,0,0", help=f"initial part pose {fields()}")
    add_pose_format_options(parser, si=False)
    parser.add_argument("--bags", default="bags", type=Path, help="folder for the recorded bag")
    parser.add_argument("--panel", action="store_true", help="start the operator panel (merging-panel) with the cell")
    parser.add_argument("--panel-port", type=int, default=PANEL_PORT, help="its port on 127.0.0.1")
    parser.add_argument("--token-file", type=Path, help="the panel's operator token file (Execute and Stop need it)")
    args = parser.parse_args(attach_signed_values(sys.argv[1:] if argv is None else argv))
    os.environ.update(dds_environment(os.environ))
    model = load_model(args.config)
    try:
        initial = pose_reader(args)(args.part_pose, "--part-pose")
    except PlanningError as error:
        print(f"merging-bringup: {error.message}", file=sys.stderr)
        return 2
    run = datetime.utcnow().strftime("merge_%Y%m%d_%H%M%S")
    log_dir = args.bags.resolve() / f"{run}_logs"
    log_dir.mkdir(parents=True)
    system = System(
        model, args.config, initial, args.bags.resolve(), run, log_dir,
        panel_port=args.panel_port if args.panel else None, panel_token_file=args.token_file,
    )  # fmt: skip
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    system.start()
    client = MergeClient("merging_bringup")
    try:
        client.wait_ready([p.name for p in model.positioners])
        print(f"cell ready ({len(system.nodes)} processes, part at {np.round(initial.position * 1e3, 3)} mm); "
              f"recording into {system.bag_directory}; Ctrl-C stops")  # fmt: skip
        if system.panel_address is not None:
            print(f"operator panel: {system.panel_address}")
        while not stop.wait(0.5):
            if system.crashed():
                print(f"node process(es) ended: {system.crashed()}", file=sys.stderr)
                break
    finally:
        client.close()
        codes = system.stop()
    print(f"stopped: exit codes {codes}; bag {system.bag_directory}")
    return 0 if all(code == 0 for code in codes.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
