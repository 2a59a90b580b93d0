#!/usr/bin/env bash
# Build and run the project's image where no base image can be pulled: a Debian 12 base made from Debian's own
# packages (debootstrap, minbase), the image of docker/Dockerfile on it (the same `make setup`), then `make demo` in
# a container. Prints how long each step took and the image's size. Not part of CI (minutes, and network access to
# deb.debian.org and PyPI). Needs root. Usage: scripts/docker_check.sh
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
base=merging-debian:12
image=merging:check
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

step() { echo "== $*"; }
seconds_since() { echo $(( $(date +%s) - $1 )); }

command -v debootstrap >/dev/null || { step "installing debootstrap"; apt-get install -y -q debootstrap >/dev/null; }
command -v dockerd >/dev/null || { step "installing docker.io"; apt-get install -y -q docker.io >/dev/null; }
if ! docker info >/dev/null 2>&1; then
  step "starting dockerd"
  (dockerd >"$work/dockerd.log" 2>&1 &)
  for _ in $(seq 30); do docker info >/dev/null 2>&1 && break; sleep 1; done
  docker info >/dev/null 2>&1 || { cat "$work/dockerd.log"; exit 1; }
fi

if ! docker image inspect "$base" >/dev/null 2>&1; then
  step "building the base $base from Debian's packages"
  start=$(date +%s)
  debootstrap --variant=minbase bookworm "$work/rootfs" http://deb.debian.org/debian >"$work/debootstrap.log"
  # this machine's extra CA certificates and pip configuration: builds behind a TLS-intercepting proxy trust what
  # the host trusts (the Dockerfile's ca-certificates installs them into the system bundle)
  mkdir -p "$work/rootfs/usr/local/share/ca-certificates"
  cp /usr/local/share/ca-certificates/*.crt "$work/rootfs/usr/local/share/ca-certificates/" 2>/dev/null || true
  if [ -f /etc/pip.conf ]; then cp /etc/pip.conf "$work/rootfs/etc/pip.conf"; fi
  tar -C "$work/rootfs" -c . | docker import - "$base" >/dev/null
  echo "base built in $(seconds_since "$start") s"
fi

step "building $image (docker/Dockerfile: make setup)"
start=$(date +%s)
docker build --build-arg BASE="$base" -f "$root/docker/Dockerfile" -t "$image" "$root" >"$work/build.log" || { tail -30 "$work/build.log"; exit 1; }
echo "image built in $(seconds_since "$start") s, $(docker image inspect -f '{{.Size}}' "$image" | awk '{printf "%.0f MB", $1 / 1e6}')"

step "make demo in a container"
start=$(date +%s)
docker run --rm --cap-add SYS_NICE "$image" make demo | tr '\r' '\n' | grep -v '^\[' | tail -8
echo "demo ran in $(seconds_since "$start") s"
