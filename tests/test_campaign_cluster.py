"""The campaign command on a real two-node Ray cluster (head + second node, separate `ray start`
processes) inside a private network namespace (loopback only), see tests/campaign_cluster.py."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from quad_campaign.testing import journal_rows, read_table

from quad_campaign.results import comparable

HELPER = Path(__file__).resolve().parent / "campaign_cluster.py"
SMOKE_TRIALS = 17  # 4 jobs x 4 seeds + 1 mission


def _unshare_allowed() -> str:
    try:
        r = subprocess.run(["unshare", "--net", "true"], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"unshare unavailable: {exc}"
    return "" if r.returncode == 0 else f"unshare --net not permitted here: {r.stderr.strip()}"


REASON = _unshare_allowed()
pytestmark = pytest.mark.skipif(bool(REASON), reason=REASON or "-")


def cluster(tmp_path, *args) -> dict:
    r = subprocess.run(["unshare", "--net", sys.executable, str(HELPER), *map(str, args)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    report = json.loads(r.stdout.strip().splitlines()[-1])
    assert "error" not in report, report
    return report


def test_smoke_on_two_nodes_equals_the_embedded_run(tmp_path):
    out, emb = tmp_path / "cluster", tmp_path / "embedded"
    report = cluster(tmp_path, "--output", out, "--embedded-output", emb)
    assert len(report["nodes"]) == 2
    assert report["cluster_rc"] == 0, report["cluster_stderr"]
    assert report["embedded_rc"] == 0, report["embedded_stderr"]
    rows = journal_rows(out)
    keys = [r["trial_key"] for r in rows]
    assert len(rows) == SMOKE_TRIALS and len(set(keys)) == SMOKE_TRIALS   # every trial ran once
    assert all(r["attempts"] == 1 and r["status"] == "ok" for r in rows)
    table = read_table(out)
    nodes = set(table.column("node_id").to_pylist())
    assert nodes <= set(report["nodes"]) and len(nodes) == 2, nodes
    assert comparable(table) == comparable(read_table(emb))


def test_killing_the_second_node_mid_campaign_loses_no_trial(tmp_path):
    out = tmp_path / "cluster"
    report = cluster(tmp_path, "--output", out, "--kill-after", 4)
    assert report["cluster_rc"] == 0, report["cluster_stderr"]
    assert 4 <= report["rows_at_kill"] < SMOKE_TRIALS, report
    table = read_table(out)
    assert table.num_rows == SMOKE_TRIALS
    assert sorted(table.column("trial").to_pylist()) == list(range(SMOKE_TRIALS))
    assert len(set(table.column("trial_key").to_pylist())) == SMOKE_TRIALS   # exactly once each
    assert set(table.column("status").to_pylist()) == {"ok"}
    retried = [r for r in table.to_pylist() if r["attempts"] > 1]
    assert retried, "the node died with trials running, yet no trial needed a second attempt"
    for r in retried:
        assert len(r["failed_attempts"]) == r["attempts"] - 1
        assert all("lost" in f for f in r["failed_attempts"]), r["failed_attempts"]
    assert any("NodeDiedError" in f or "WorkerCrashedError" in f
               for r in retried for f in r["failed_attempts"])
