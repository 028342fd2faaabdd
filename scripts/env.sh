# Source this file for a shell where `ros2 run quad_sim plant`, `import rclpy` and
# `import quad_msgs.msg` work:   source scripts/env.sh
# It activates .venv, overlays the built workspace ros2_ws/install, keeps DDS on loopback
# (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) with ROS_DOMAIN_ID defaulting to 42, and, only when
# no real ros2 command is on PATH, appends the minimal `ros2` of scripts/ros2cli (run, pkg).
# Run scripts/setup.sh first (it builds what this file sources).
if [ -n "${BASH_SOURCE[0]:-}" ]; then _qs_here="${BASH_SOURCE[0]}"; else _qs_here="${(%):-%x}"; fi
ROOT=$(cd "$(dirname "$_qs_here")/.." && pwd)
unset _qs_here
if [ ! -f "$ROOT/ros2_ws/install/local_setup.bash" ] || [ ! -x "$ROOT/.venv/bin/python" ]; then
  echo "quadstack: not set up yet; run $ROOT/scripts/setup.sh first" >&2
  return 1 2>/dev/null || exit 1
fi
# shellcheck disable=SC1091
. "$ROOT/scripts/env_common.sh"
# colcon's setup files read unset variables: relax `set -u` of a strict caller while sourcing.
_qs_nounset=$(set +o | grep nounset)
set +u
# shellcheck disable=SC1091
if [ -n "${ZSH_VERSION:-}" ]; then . "$ROOT/ros2_ws/install/local_setup.zsh"; else . "$ROOT/ros2_ws/install/local_setup.bash"; fi
eval "$_qs_nounset"
unset _qs_nounset
export QUADSTACK_ROOT="$ROOT"
if ! command -v ros2 >/dev/null 2>&1; then
  export PATH="$PATH:$ROOT/scripts/ros2cli"
fi
