"""The controller tuning protocol (bench/bench_tracking.py --tune): every search starts from the
same loops, within what the control rate realises, and a tiny run writes a well-formed entry of
config/tuned_gains.yaml's shape. The full search (10 CPU-minutes per controller) is not rerun
here; test_tuned_defaults.py in quad_control ties the shipped defaults to its recorded result."""
import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from quad_control.tuning import channel_gains, sampling_violations

BENCH = Path(__file__).resolve().parents[1] / "bench"


@pytest.fixture(scope="module")
def bench_tracking():
    spec = importlib.util.spec_from_file_location("bench_tracking", BENCH / "bench_tracking.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name", ["pid", "lqr", "ladrc"])
def test_every_search_starts_within_the_control_rate(bench_tracking, name):
    start = bench_tracking.log_controller(name, bench_tracking.TUNE_START[name])
    assert sampling_violations(start) == []
    assert set(bench_tracking.TUNE_KNOBS[name]) <= set(bench_tracking.TUNE_START[name])


def test_lqr_starts_from_the_loops_pid_starts_from(bench_tracking):
    # LQR's start weights are fitted so that its cascade realisation has PID's start gains:
    # (kp, kd, ki) of the position channels and (kp, kd) of roll/pitch (LQR's design has no
    # attitude integral) within 1 %, yaw (its rate weight is not searched) within 12 %.
    pid = channel_gains(bench_tracking.log_controller("pid", bench_tracking.TUNE_START["pid"]))
    lqr = channel_gains(bench_tracking.log_controller("lqr", bench_tracking.TUNE_START["lqr"]))
    for channel, terms, tolerance in (("xy", 3, 0.01), ("z", 3, 0.01), ("rp", 2, 0.01),
                                      ("yaw", 3, 0.12)):
        for i in range(terms):
            assert lqr[channel][i] == pytest.approx(pid[channel][i], rel=tolerance), (channel, i)
    assert lqr["rp"][2] == 0.0


def test_a_tiny_tuning_run_writes_an_entry_of_every_knob_within_its_budget(bench_tracking, tmp_path):
    out = tmp_path / "tuned.yaml"
    proc = subprocess.run([sys.executable, str(BENCH / "bench_tracking.py"), "--tune", "--workers", "1",
                           "--controllers", "lqr", "--budget", "3", "--tuned-file", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "[lqr] stage 2: best tuning cost" in proc.stdout
    entry = yaml.safe_load(out.read_text())["lqr"]
    assert entry["budget"] == 3 and 1 <= entry["evaluations"] <= 6
    assert entry["options"] == {}
    assert set(entry["gains"]) == set(bench_tracking.TUNE_KNOBS["lqr"])
    assert math.isfinite(entry["cost"]) and entry["cost"] > 0.0
    # What the run prints is what it records (4 significant digits, the defaults' precision).
    printed = float(proc.stdout.split("[lqr] gains (tuning cost ")[1].split(" m,")[0])
    assert entry["cost"] == pytest.approx(printed, rel=1e-3)
