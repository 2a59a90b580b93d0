#!/usr/bin/env bash
# Build every workspace package with colcon against the project venv.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
# shellcheck disable=SC1091
source .venv/bin/activate
export AMENT_PREFIX_PATH="$root/.venv" CMAKE_PREFIX_PATH="$root/.venv"
colcon --log-base log build --symlink-install \
  --base-paths tf2_msgs merging_interfaces merging_core merging_ros merging_planner_node merging_axis_driver merging_sim merging_bringup merging_panel merging_metrology \
  --event-handlers console_cohesion- summary+ \
  --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$root/.venv/bin/python"
# The simulated part's compiled integration (numba) is compiled here once and cached beside its source, not in
# the first simulation a test or the demo starts (~10 s on a slow machine)
(
  set +u
  # shellcheck disable=SC1091
  source install/setup.bash
  python -c "import merging_sim.part_dynamics"
)
