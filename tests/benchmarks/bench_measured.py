"""Measured alignment over runs with different random calibration errors and tracker noise: the open-loop error
(the ground truth after the nominal move), the final ground-truth error, the corrections taken, and how the pose
estimator's reported uncertainty compares with its actual error (ground truth: the simulation's part pose).
Prints figures; asserts nothing. Run: source env.sh && python tests/benchmarks/bench_measured.py [runs]"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from merging_bringup.bag_reader import read_recording
from merging_core.pose import Pose
from merging_ros.conversions import pose_from_msg, seconds


def truth_at(recording, record) -> Pose:
    times = np.array(recording.part_time)
    k = int(np.argmin(np.abs(times - seconds(record.header.stamp))))
    return Pose(np.array(recording.part_position[k]), Rotation.from_quat(recording.part_quaternion[k]))


def main() -> None:
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    print(f"{'seed':>5}{'open loop mm':>14}{'final mm':>10}{'final deg':>11}{'corrections':>13}{'ok':>4}")
    ratios, outcomes = [], []
    for seed in range(1, runs + 1):
        with tempfile.TemporaryDirectory() as folder:
            demo = [sys.executable, "-m", "merging_bringup.demo", "--bags", folder, "--measured", "--seed", str(seed)]
            done = subprocess.run(demo, capture_output=True, text=True, timeout=300)
            bag = next(p for p in Path(folder).iterdir() if (p / "metadata.yaml").exists())
            recording = read_recording(bag)
        iterations = recording.alignment_iterations
        if not iterations:
            print(f"{seed:>5}  no move recorded: {done.stdout.strip().splitlines()[-6:]}")
            outcomes.append((np.nan, np.inf, np.inf, -1, False))
            continue
        target = pose_from_msg(iterations[0].target, "target")
        errors = [truth_at(recording, record).distance_to(target) for record in iterations]
        for record in iterations:
            difference = pose_from_msg(record.measured.pose.pose, "measured").distance_to(truth_at(recording, record))
            ratios.append(difference[0] / (np.sqrt(3.0) * record.measured.position_sigma))
        final = errors[-1]
        ok = done.returncode == 0 and final[0] <= 5e-5 and final[1] <= np.radians(0.003)
        outcomes.append((errors[0][0], final[0], np.degrees(final[1]), len(iterations) - 1, ok))
        print(
            f"{seed:>5}{errors[0][0] * 1e3:>14.4f}{final[0] * 1e3:>10.4f}{np.degrees(final[1]):>11.5f}"
            f"{len(iterations) - 1:>13}{'yes' if ok else 'NO':>4}"
        )
    open_loop, final, angle, corrections, ok = (np.array(column) for column in zip(*outcomes, strict=True))
    open_loop = open_loop[np.isfinite(open_loop)]
    print(
        f"open loop {open_loop.min() * 1e3:.3f}-{open_loop.max() * 1e3:.3f} mm; final {final.max() * 1e3:.4f} mm, "
        f"{angle.max():.5f} deg at most; corrections {int(corrections.min())}-{int(corrections.max())}; "
        f"{int(ok.sum())} of {len(ok)} within 0.05 mm / 0.003 deg"
    )
    ratios = np.array(ratios)
    print(
        f"estimate error / (sqrt(3) sigma) over {len(ratios)} measurements: RMS {np.sqrt(np.mean(ratios**2)):.2f}, "
        f"max {ratios.max():.2f} (1 = the reported uncertainty is the actual one)"
    )


if __name__ == "__main__":
    main()
