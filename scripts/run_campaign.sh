#!/usr/bin/env bash
# Run an experiment campaign from nothing: set up (or update) the environment, then run the
# quad_campaign command on an embedded Ray instance (this machine's cores, loopback only) or on
# a Ray cluster given by --address / RAY_ADDRESS.
# Usage: scripts/run_campaign.sh CAMPAIGN [--address ADDR] [--workers N] [--output DIR] [--resume] [--seeds N]
#        scripts/run_campaign.sh --list        (bundled campaigns)   scripts/run_campaign.sh --help
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$ROOT/scripts/setup.sh" --quiet >&2
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec ros2 run quad_campaign campaign "$@"
