#!/usr/bin/env bash
# Set up quadstack from nothing, or bring an existing set-up up to date:
#   1. check the machine has what the build needs (Python 3.11/3.12 with venv and headers, cmake, gcc, g++, make)
#   2. create the project-local virtual environment .venv
#   3. install the pinned Python packages (ROS 2 Jazzy wheels included) from requirements.txt
#   4. make the wheels' CMake export files point at this environment's Python and numpy headers
#   5. build the colcon workspace ros2_ws (quad_msgs typesupport and the Python packages)
#   6. compile the planner's numba kernels into their on-disk cache (keeps a cold compile out of the first plan)
# Every step is idempotent: a second run reuses .venv and rebuilds only what changed.
#
# Usage: scripts/setup.sh [--bench] [--quiet]
#   --bench  also install the optional outside baselines of bench/ (rotorpy, pyswarms)
#   --quiet  print only the step headers and failures
# Environment: QUADSTACK_PYTHON picks the interpreter (default: python3.11, python3.12, then python3).
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
VENV="$ROOT/.venv"
WS="$ROOT/ros2_ws"
BENCH=0
QUIET=0
# The help is the header comment: the lines after the shebang up to the first that is not a
# comment, without their '# ' (so it cannot drift out of step with the header's length).
usage() {
  local line
  { read -r line
    while IFS= read -r line && [[ $line == '#'* ]]; do line=${line#\#}; printf '%s\n' "${line# }"; done
  } < "${BASH_SOURCE[0]}"
}
for arg in "$@"; do
  case "$arg" in
    --bench) BENCH=1 ;;
    --quiet) QUIET=1 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "setup.sh: unknown option '$arg' (try --help)" >&2; exit 2 ;;
  esac
done

STEP=0
STEPS=6
STEP_NAME=""
step() { STEP=$((STEP + 1)); STEP_NAME=$1; STEP_T0=$(date +%s); printf '[setup %d/%d] %s\n' "$STEP" "$STEPS" "$1"; }
done_step() { printf '[setup %d/%d] %s: %s (%ss)\n' "$STEP" "$STEPS" "$STEP_NAME" "$1" "$(( $(date +%s) - STEP_T0 ))"; }
fail() { printf '\n[setup] FAILED at step %d/%d (%s): %s\n' "$STEP" "$STEPS" "$STEP_NAME" "$1" >&2; exit 1; }
# Run a command; keep its output in a log, show the tail only when it fails.
run_logged() {
  local log=$1; shift
  if [ "$QUIET" = 1 ]; then
    "$@" >"$log" 2>&1 || { tail -n 40 "$log" >&2; return 1; }
  else
    "$@" 2>&1 | tee "$log" | grep --line-buffered -v -e '^WARNING: Location' -e '^\s*$' || true
    return "${PIPESTATUS[0]}"
  fi
}
mkdir -p "$ROOT/.setup"
LOGS="$ROOT/.setup"

# ---------------------------------------------------------------------------------------------
step "checking prerequisites"
missing=()
PY=""
for cand in ${QUADSTACK_PYTHON:-} python3.11 python3.12 python3; do
  if command -v "$cand" >/dev/null 2>&1 \
     && "$cand" -c 'import sys; sys.exit(0 if sys.version_info[:2] in ((3, 11), (3, 12)) else 1)' 2>/dev/null; then
    PY=$(command -v "$cand"); break
  fi
done
if [ -z "$PY" ]; then
  missing+=("Python 3.11 or 3.12 (Debian/Ubuntu: apt-get install python3.11 or python3.12; ROS 2 Jazzy wheels exist for CPython 3.10-3.12)")
else
  PYV=$("$PY" -c 'import sys; print("%d.%d" % sys.version_info[:2])')
  "$PY" -c 'import venv, ensurepip' 2>/dev/null \
    || missing+=("the venv/ensurepip modules of $PY (Debian/Ubuntu: apt-get install python$PYV-venv)")
  inc=$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
  [ -f "$inc/Python.h" ] \
    || missing+=("the Python $PYV headers ($inc/Python.h) (Debian/Ubuntu: apt-get install python$PYV-dev)")
fi
command -v cmake >/dev/null 2>&1 || missing+=("cmake (Debian/Ubuntu: apt-get install cmake)")
command -v gcc >/dev/null 2>&1 || command -v cc >/dev/null 2>&1 || missing+=("a C compiler (Debian/Ubuntu: apt-get install gcc)")
command -v g++ >/dev/null 2>&1 || command -v c++ >/dev/null 2>&1 || missing+=("a C++ compiler (Debian/Ubuntu: apt-get install g++)")
command -v make >/dev/null 2>&1 || missing+=("make (Debian/Ubuntu: apt-get install make)")
if command -v cmake >/dev/null 2>&1; then
  cmv=$(cmake --version | head -n1 | grep -oE '[0-9]+\.[0-9]+' | head -n1)
  [ "$(printf '%s\n3.16\n' "$cmv" | sort -V | head -n1)" = "3.16" ] \
    || missing+=("cmake >= 3.16 (found $cmv; Debian/Ubuntu: apt-get install cmake)")
fi
if [ ${#missing[@]} -gt 0 ]; then
  msg="this machine lacks:"
  for m in "${missing[@]}"; do msg="$msg
  - $m"; done
  fail "$msg
Nothing was changed. Install the packages above and run setup again."
fi
done_step "python $PYV ($PY), $(cmake --version | head -n1), $(gcc --version 2>/dev/null | head -n1 || echo cc)"

# ---------------------------------------------------------------------------------------------
step "virtual environment .venv"
if [ -x "$VENV/bin/python" ] && "$VENV/bin/python" -c 'import sys' 2>/dev/null; then
  done_step "reusing $VENV ($("$VENV/bin/python" --version))"
else
  rm -rf "$VENV"
  "$PY" -m venv "$VENV" || fail "python -m venv $VENV failed"
  done_step "created $VENV"
fi
VPY="$VENV/bin/python"

# ---------------------------------------------------------------------------------------------
step "python packages (pinned in requirements.txt)"
base_hash=$(sha256sum < "$ROOT/requirements.txt" | cut -c1-16)
bench_hash=$(cat "$ROOT/requirements.txt" "$ROOT/requirements-bench.txt" | sha256sum | cut -c1-16)
if [ "$BENCH" = 1 ]; then req="$ROOT/requirements-bench.txt"; stamp="$VENV/.quadstack-bench"; want=$bench_hash
else req="$ROOT/requirements.txt"; stamp="$VENV/.quadstack-base"; want=$base_hash; fi
if [ "$(cat "$stamp" 2>/dev/null || true)" = "$want" ]; then
  done_step "up to date"
else
  run_logged "$LOGS/pip.log" "$VPY" -m pip install --disable-pip-version-check --no-input -r "$req" \
    || fail "pip install -r $(basename "$req") failed (log: $LOGS/pip.log)"
  echo "$base_hash" > "$VENV/.quadstack-base"   # the bench set includes the base set
  echo "$want" > "$stamp"
  done_step "installed"
fi

# ---------------------------------------------------------------------------------------------
step "pointing the wheels' CMake exports at this environment"
# The Jazzy wheels were built in a manylinux image: their rosidl_generator_py CMake export files
# name /opt/python/cpXY-cpXY/... include directories, which CMake refuses when they do not exist.
# Rewrite them to this interpreter's headers and this venv's numpy, inside .venv only.
"$VPY" "$ROOT/scripts/fix_wheel_cmake.py" "$VENV" || fail "could not rewrite the CMake export files under $VENV/share"
done_step "done"

# ---------------------------------------------------------------------------------------------
step "colcon build of ros2_ws"
# shellcheck disable=SC1091
source "$ROOT/scripts/env_common.sh"
cd "$WS"
build_args=(build --symlink-install --event-handlers console_cohesion- console_stderr-)
# ros2_ws/src/tf2_msgs stands in for ROS's tf2_msgs, which the PyPI wheels lack; where an
# installed ROS 2 (apt: /opt/ros/jazzy) provides the real one, that one is used and ours skipped.
skipped=()
IFS=: read -r -a prefixes <<< "${AMENT_PREFIX_PATH:-}"
for prefix in "${prefixes[@]}"; do
  case "$prefix" in "$WS/install"|"$WS/install/"*|"") continue ;; esac
  if [ -f "$prefix/share/ament_index/resource_index/packages/tf2_msgs" ]; then
    skipped+=(tf2_msgs); build_args+=(--packages-skip tf2_msgs); break
  fi
done
build_args+=(--cmake-args -DPython3_EXECUTABLE="$VPY" -DBUILD_TESTING=OFF -DCMAKE_BUILD_TYPE=Release)
run_logged "$LOGS/colcon.log" "$VENV/bin/colcon" "${build_args[@]}" \
  || fail "colcon build failed (log: $LOGS/colcon.log; per-package logs under $WS/log/latest_build)"
# Every package of the workspace must be in the install space (a stale install folder of a
# package that no longer exists does not count).
packages=()
for xml in "$WS"/src/*/package.xml; do
  pkg=$(basename "$(dirname "$xml")")
  case " ${skipped[*]:-} " in *" $pkg "*) continue ;; esac
  packages+=("$pkg")
done
not_built=()
for pkg in "${packages[@]}"; do
  [ -f "$WS/install/$pkg/share/ament_index/resource_index/packages/$pkg" ] || not_built+=("$pkg")
done
[ ${#not_built[@]} -eq 0 ] || fail "colcon build left out ${not_built[*]} (log: $LOGS/colcon.log)"
done_step "built ${#packages[@]} packages: ${packages[*]}${skipped[*]:+ (skipped ${skipped[*]}: an installed ROS 2 provides it)}"

# ---------------------------------------------------------------------------------------------
step "compiling the planner's numba kernels"
# numba compiles the path cost and the optimisers' kernels on first use and caches them beside
# the sources; doing it here keeps the 20-80 s of a cold compile out of the first plan request
# (and out of the graph tests).  Later runs load the cache in about a second.
run_logged "$LOGS/numba.log" env PYTHONPATH="$WS/src/quad_planner${PYTHONPATH:+:$PYTHONPATH}" "$VPY" -c \
  "from quad_planner.planning import warm_up; print(f'{warm_up():.1f} s')" \
  || fail "compiling the planner's kernels failed (log: $LOGS/numba.log)"
done_step "ready ($(tail -n 1 "$LOGS/numba.log"))"
echo "[setup] ready: source scripts/env.sh for a shell with ros2, rclpy and quad_msgs"
