#!/usr/bin/env bash
# Re-pin requirements.txt (and requirements-bench.txt) from requirements/*.in in a throw-away venv.
# Only distributions that pip itself installed are pinned: the ROS wheels also drop egg-info
# folders (std_msgs, rclpy, ...) that are not installable names on any index.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
py=${QUADSTACK_PYTHON:-python3.11}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
freeze() {
  "$tmp/venv/bin/python" - <<'PY'
import importlib.metadata as md
rows = set()
for d in md.distributions():
    if (d.read_text("INSTALLER") or "").strip() == "pip" and d.metadata["Name"] != "pip":
        rows.add(f"{d.metadata['Name']}=={d.version}")
print("\n".join(sorted(rows, key=str.lower)))
PY
}
"$py" -m venv "$tmp/venv"
"$tmp/venv/bin/pip" install -q -r "$here/requirements/base.in"
freeze > "$tmp/base.lock"
"$tmp/venv/bin/pip" install -q -r "$here/requirements/bench.in"
freeze > "$tmp/all.lock"
{
  echo "# Exact pins of the quadstack environment (Python 3.11 or 3.12, ROS 2 Jazzy from PyPI wheels)."
  echo "# Generated from requirements/base.in by scripts/lock_requirements.sh; edit base.in, then re-lock."
  cat "$tmp/base.lock"
} > "$here/requirements.txt"
{
  echo "# Optional outside baselines for bench/ (rotorpy, pyswarms); installed by scripts/setup.sh --bench."
  echo "-r requirements.txt"
  comm -13 <(sort "$tmp/base.lock") <(sort "$tmp/all.lock")
} > "$here/requirements-bench.txt"
echo "locked $(grep -vc '^#' "$here/requirements.txt") base and $(grep -vc -e '^#' -e '^-r' "$here/requirements-bench.txt") bench pins"
