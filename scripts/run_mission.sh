#!/usr/bin/env bash
# The main job, from nothing: set up (or update) the environment, then run the full-stack demo:
# plan a path with HAMT-AISL-PSO on the default map, fly it with LADRC, record every topic to MCAP,
# and write the Rerun recording, figures and metrics.
# Usage: scripts/run_mission.sh [mission options]   (scripts/run_mission.sh --help lists them)
# After set-up it is exactly `ros2 run quad_bringup mission [mission options]`.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$ROOT/scripts/setup.sh" --quiet
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec ros2 run quad_bringup mission "$@"
