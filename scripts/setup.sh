#!/usr/bin/env bash
# Installs everything tsfuzzy-testbed needs on a fresh Debian/Ubuntu machine:
# the OSMesa library for headless rendering (apt) and the package itself (pip).
#   bash scripts/setup.sh          # runtime
#   bash scripts/setup.sh --test   # runtime + test and cluster (Ray) extras
set -euo pipefail
cd "$(dirname "$0")/.."
if ! ldconfig -p 2>/dev/null | grep -q libOSMesa; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq libosmesa6 >/dev/null
fi
extra=""; [ "${1:-}" = "--test" ] && extra="[test,cluster]"   # cluster: Ray, so the Ray backend is tested
python -m pip install -q --upgrade pip
python -m pip install -q -e ".${extra}"
