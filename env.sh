# Source this file (bash): `source env.sh` gives a shell with rclpy and every workspace package.
_merging_root=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
if [ ! -f "$_merging_root/install/setup.bash" ]; then
  echo "env.sh: run 'make setup' first" >&2
  return 1 2>/dev/null || exit 1
fi
# shellcheck disable=SC1091
source "$_merging_root/.venv/bin/activate"
export AMENT_PREFIX_PATH="$_merging_root/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export CMAKE_PREFIX_PATH="$_merging_root/.venv${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# shellcheck disable=SC1091
source "$_merging_root/install/setup.bash"
# DDS on this host only unless the environment says otherwise (merging_ros.dds_environment)
eval "$(python -m merging_ros.dds_environment)"
# ament_python console scripts live in install/<pkg>/lib/<pkg> (for `ros2 run`); put them on PATH too.
for _merging_bin in "$_merging_root"/install/*/lib/merging_*; do
  case ":$PATH:" in *":$_merging_bin:"*) ;; *) PATH="$_merging_bin:$PATH" ;; esac
done
export PATH
unset _merging_bin
unset _merging_root
