#!/usr/bin/env bash
# Create the project venv from requirements.lock and make the ROS 2 wheels' CMake files usable here.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
venv="$root/.venv"
python=${PYTHON:-python3.11}

if [ ! -x "$venv/bin/python" ]; then
  "$python" -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --upgrade "pip==23.2.1" "setuptools==65.5.0"
"$venv/bin/pip" install --quiet -r "$root/requirements.lock"

# The wheels' CMake exports carry the wheel build machine's Python paths; point them at this venv.
include_dir=$("$venv/bin/python" -c "import sysconfig; print(sysconfig.get_paths()['include'])")
site_packages=$("$venv/bin/python" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
# (nothing left to patch when the venv was set up before: grep then finds no file)
{ grep -rlZ --include='*.cmake' '/opt/python/cp311-cp311' "$venv/share" 2>/dev/null || true; } |
  xargs -0 -r sed -i \
    -e "s#/opt/python/cp311-cp311/include/python3.11#$include_dir#g" \
    -e "s#/opt/python/cp311-cp311/lib/python3.11/site-packages#$site_packages#g"
if grep -rq --include='*.cmake' '/opt/python/cp311-cp311' "$venv/share"; then
  echo "setup_venv: unpatched /opt/python paths remain in $venv/share" >&2
  exit 1
fi
