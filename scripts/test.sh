#!/usr/bin/env bash
# The whole test suite, from nothing: sets up (or updates) the environment, then runs the core
# tests of every package and the graph tests (real nodes in separate processes over DDS).
# Usage: scripts/test.sh [pytest args...]     e.g. scripts/test.sh -k recorder -x
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$ROOT/scripts/setup.sh" --quiet
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
cd "$ROOT"
echo "[test] pytest on $(nproc) cores (ROS_AUTOMATIC_DISCOVERY_RANGE=$ROS_AUTOMATIC_DISCOVERY_RANGE; each graph test leases its own ROS_DOMAIN_ID)"
exec python -m pytest "$@"
