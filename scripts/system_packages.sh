#!/usr/bin/env bash
# The system packages the project needs beyond Python 3.11: Debian's chromium, the browser the operator panel's
# tests drive through Playwright (which cannot download its own here). Installed with apt when missing (as root).
set -euo pipefail
if [ -x /usr/bin/chromium ]; then
  exit 0
fi
if [ "$(id -u)" -ne 0 ] || ! command -v apt-get >/dev/null; then
  echo "system_packages: /usr/bin/chromium is missing; install Debian's chromium package (apt-get install chromium)" >&2
  exit 1
fi
echo "system_packages: installing chromium (apt)"
export DEBIAN_FRONTEND=noninteractive
apt-get update -q >/dev/null
apt-get install -y -q --no-install-recommends chromium >/dev/null
