#!/usr/bin/env python3
"""A two-node Ray cluster on 127.0.0.1 inside a private network namespace, and campaigns on it.

Run by tests/test_campaign_cluster.py as ``unshare --net python tests/campaign_cluster.py ...``:
inside the namespace only loopback exists, so Ray's node address is 127.0.0.1 and nothing
reaches another host. Starts a head and a second node (2 CPUs each: a mission trial needs 2) as separate ``ray start --block``
processes (each in its own process group, token authentication off: RAY_AUTH_MODE=disabled,
allowed only because nothing outside the namespace can connect), runs the ``campaign`` command
against the cluster with ``--address`` (optionally SIGKILLing the second node's whole process
group once ``--kill-after`` trials have finished), optionally runs the same campaign on an
embedded instance for comparison, stops both nodes, and prints a JSON report on stdout.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from quad_campaign.testing import descendants

PORT = 6379
CLI = [sys.executable, "-m", "quad_campaign.cli"]


def journal_count(output: Path) -> int:
    path = output / "trials.jsonl"
    return len(path.read_text().splitlines()) if path.is_file() else 0


def wait_port(port: int, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            return
        except OSError:
            time.sleep(0.2)
    raise RuntimeError(f"nothing listens on 127.0.0.1:{port} after {timeout} s")


def wait_nodes(count: int, timeout: float) -> list:
    import ray

    ray.init(address=f"127.0.0.1:{PORT}", log_to_driver=False, logging_level="ERROR")
    try:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            alive = [n["NodeID"] for n in ray.nodes() if n["Alive"]]
            if len(alive) >= count:
                return alive
            time.sleep(0.3)
        raise RuntimeError(f"fewer than {count} Ray nodes alive after {timeout} s")
    finally:
        ray.shutdown()


def running_trial(launcher: int) -> bool:
    """Whether a Ray worker of the node started by ``launcher`` runs a trial (Ray titles a busy
    worker after its task function: ``ray::_trial_task``; workers are the raylet's children, in
    process groups of their own)."""
    for pid in descendants(launcher):
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as fh:
                if b"_trial_task" in fh.read():
                    return True
        except OSError:
            continue
    return False


def kill_node(proc: subprocess.Popen, sig=signal.SIGKILL) -> None:
    """``sig`` to every process of a node: the ``ray start`` launcher's group and all that
    descends from it (the raylet's workers have process groups of their own)."""
    for pid in descendants(proc.pid):
        try:
            os.kill(pid, sig)
        except ProcessLookupError:
            pass
    try:
        os.killpg(proc.pid, sig)
    except ProcessLookupError:
        pass


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--campaign", default="smoke")
    ap.add_argument("--output", type=Path, required=True, help="cluster run's output folder")
    ap.add_argument("--embedded-output", type=Path, default=None,
                    help="also run the campaign on an embedded instance into this folder")
    ap.add_argument("--kill-after", type=int, default=0,
                    help="SIGKILL the second node's processes after this many finished trials")
    args = ap.parse_args()

    subprocess.run(["ip", "link", "set", "lo", "up"], check=True)
    env = dict(os.environ, RAY_AUTH_MODE="disabled", RAY_USAGE_STATS_ENABLED="0",
               # Notice a dead node within ~2 s instead of the default tens of seconds.
               RAY_health_check_period_ms="500", RAY_health_check_timeout_ms="500",
               RAY_health_check_failure_threshold="3", RAY_health_check_initial_delay_ms="0")
    os.environ.update(env)
    temp = Path(tempfile.mkdtemp(prefix="quadstack-ray-ns-"))
    logs = temp / "logs"
    logs.mkdir()
    report = {"kill_after": args.kill_after}
    head = worker = None
    try:
        head = subprocess.Popen(
            ["ray", "start", "--head", "--block", f"--port={PORT}", "--node-manager-port=6380",
             "--num-cpus=2", "--include-dashboard=false", "--disable-usage-stats",
             f"--temp-dir={temp / 'ray'}"],
            env=env, stdout=open(logs / "head.log", "w"), stderr=subprocess.STDOUT,
            start_new_session=True)
        wait_port(PORT, 60)
        worker = subprocess.Popen(
            ["ray", "start", "--block", f"--address=127.0.0.1:{PORT}", "--node-manager-port=6381",
             "--num-cpus=2", "--disable-usage-stats"],
            env=env, stdout=open(logs / "worker.log", "w"), stderr=subprocess.STDOUT,
            start_new_session=True)
        report["nodes"] = wait_nodes(2, 60)
        t0 = time.monotonic()
        run = subprocess.Popen(CLI + [args.campaign, "--address", f"127.0.0.1:{PORT}", "--output",
                                      str(args.output), "--quiet"],
                               env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if args.kill_after:
            deadline = time.monotonic() + 120
            # Kill once enough trials finished and the second node is busy with one, so that
            # a trial is certainly lost with it.
            while run.poll() is None and time.monotonic() < deadline and not (
                    journal_count(args.output) >= args.kill_after and running_trial(worker.pid)):
                time.sleep(0.02)
            report["rows_at_kill"] = journal_count(args.output)
            kill_node(worker)
            worker.wait(10)
            report["killed_at"] = time.monotonic() - t0
        out, err = run.communicate(timeout=240)
        report.update(cluster_rc=run.returncode, cluster_stderr=err[-3000:],
                      cluster_wall=time.monotonic() - t0)
        if args.embedded_output is not None:
            emb = subprocess.run(CLI + [args.campaign, "--workers", "2", "--output",
                                        str(args.embedded_output), "--quiet"],
                                 env={k: v for k, v in env.items() if k != "RAY_ADDRESS"},
                                 capture_output=True, text=True, timeout=240)
            report.update(embedded_rc=emb.returncode, embedded_stderr=emb.stderr[-3000:])
    except Exception as exc:  # reported to the test, which fails with it
        report["error"] = f"{type(exc).__name__}: {exc}"
        for name in ("head.log", "worker.log"):
            p = logs / name
            if p.is_file():
                report[name] = p.read_text()[-2000:]
    finally:
        # A test cluster keeps nothing worth a graceful stop (its temp folder goes next).
        for proc in (worker, head):
            if proc is not None:
                kill_node(proc)
                proc.wait(10)
        shutil.rmtree(temp, ignore_errors=True)
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
