"""The campaign command on an embedded Ray instance: refusal before running, determinism across
worker counts, loopback-only sockets, and --resume after SIGINT. Real Ray processes, real files."""
from __future__ import annotations

import signal
import subprocess

from quad_campaign.results import comparable
from quad_campaign.testing import (CLI, group_gone, journal_rows, non_loopback_listeners,
                                   read_table, stop_group, wait_for_rows)

SMOKE_TRIALS = 17  # 4 jobs x 4 seeds + 1 mission (deterministic: one seed)


def run_cli(*args, timeout=240):
    return subprocess.run(CLI + [str(a) for a in args], capture_output=True, text=True, timeout=timeout)


def start_smoke(workers, output):
    """The smoke campaign as a background command in its own process group."""
    return subprocess.Popen(CLI + ["smoke", "--workers", str(workers), "--output", str(output), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def test_a_bad_campaign_is_refused_before_anything_runs(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("kind: plan\nfactors:\n  algorithm: [pso]\n  n_subswarms: [3, 0]\n")
    out = tmp_path / "out"
    r = run_cli(bad, "--output", out)
    assert r.returncode == 2, r.stderr
    assert str(bad) in r.stderr and "n_subswarms" in r.stderr
    assert not out.exists()                      # no journal, no table: nothing ran
    assert "Ray" not in r.stderr                 # and no Ray instance was started


def test_same_table_with_one_and_two_workers_and_ray_listens_on_loopback_only(tmp_path):
    two = tmp_path / "two"
    proc = start_smoke(2, two)
    try:
        wait_for_rows(two, 1, proc, timeout=180)   # Ray is up and working
        bad, seen = non_loopback_listeners(proc.pid)
        _, err = proc.communicate(timeout=180)
    finally:
        stop_group(proc)
    assert proc.returncode == 0, err
    assert seen >= 3, "no Ray listener found: the loopback check saw nothing"
    assert bad == [], f"Ray sockets on a non-loopback address: {bad}"
    assert group_gone(proc.pid), "Ray processes outlived the campaign"

    one = tmp_path / "one"
    r = run_cli("smoke", "--workers", "1", "--output", one, "--quiet")
    assert r.returncode == 0, r.stderr
    t1, t2 = read_table(one), read_table(two)
    assert t1.num_rows == t2.num_rows == SMOKE_TRIALS
    assert comparable(t1) == comparable(t2)
    assert set(t2.column("status").to_pylist()) == {"ok"}
    assert t2.column("trial").to_pylist() == list(range(SMOKE_TRIALS))
    for name in ("results.csv", "summary.md", "box_cost.png", "curve_convergence.png"):
        assert (two / name).is_file(), name
    assert "HAMT-AISL-PSO / PSO mean cost" in (two / "summary.md").read_text()


def test_resume_after_sigint_runs_only_the_missing_trials(tmp_path):
    out = tmp_path / "run"
    proc = start_smoke(1, out)
    try:
        wait_for_rows(out, 3, proc, timeout=180)
        proc.send_signal(signal.SIGINT)            # the command alone, as `kill -INT` would
        _, err = proc.communicate(timeout=60)
    finally:
        stop_group(proc)
    assert proc.returncode == 130, err
    assert "--resume" in err
    assert group_gone(proc.pid), "the interrupted campaign left Ray processes behind"
    kept = journal_rows(out)
    assert 3 <= len(kept) < SMOKE_TRIALS
    assert read_table(out).num_rows == len(kept)   # finished trials were written out

    r = run_cli("smoke", "--workers", "2", "--output", out, "--resume", "--quiet")
    assert r.returncode == 0, r.stderr
    assert f"{SMOKE_TRIALS - len(kept)} trial(s) run, {len(kept)} kept from before" in r.stderr
    rows = journal_rows(out)
    assert len(rows) == SMOKE_TRIALS and len({x["trial_key"] for x in rows}) == SMOKE_TRIALS
    table = read_table(out)
    assert table.column("trial").to_pylist() == list(range(SMOKE_TRIALS))

    again = run_cli("smoke", "--output", out, "--quiet")
    assert again.returncode == 2 and "--resume" in again.stderr   # never silently overwritten
