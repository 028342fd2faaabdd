"""Helpers for the campaign tests (no ROS): run the ``campaign`` command, read its output, find a
process tree's listening sockets, stop a process group."""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

CLI = [sys.executable, "-m", "quad_campaign.cli"]
LOOPBACK = ("127.", "[::ffff:127.", "::ffff:127.", "[::1]", "::1")


def journal_rows(output: Path) -> list[dict]:
    path = Path(output) / "trials.jsonl"
    if not path.is_file():
        return []
    rows = []
    for line in path.read_text().splitlines():
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            pass
    return rows


def read_table(output: Path):
    import pyarrow.parquet as pq

    return pq.read_table(Path(output) / "results.parquet")


def wait_for_rows(output: Path, count: int, proc: subprocess.Popen, timeout: float) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        n = len(journal_rows(output))
        if n >= count:
            return n
        if proc.poll() is not None:
            raise AssertionError(f"campaign exited early ({proc.returncode}) with {n} rows")
        time.sleep(0.2)
    raise AssertionError(f"fewer than {count} trials finished within {timeout} s")


def descendants(root: int) -> set[int]:
    """PIDs of ``root`` and every process below it (from /proc)."""
    parent = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as fh:
                stat = fh.read()
        except OSError:
            continue
        # "pid (comm) state ppid ...": comm may hold spaces or parentheses.
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        parent[int(entry)] = ppid
    out = {root}
    changed = True
    while changed:
        changed = False
        for pid, ppid in parent.items():
            if ppid in out and pid not in out:
                out.add(pid)
                changed = True
    return out


def listeners() -> list[tuple[str, int]]:
    """(local address, pid) of every listening TCP/UDP socket that ``ss`` can attribute."""
    text = subprocess.run(["ss", "-ltnupH"], capture_output=True, text=True, check=True).stdout
    out = []
    for line in text.splitlines():
        fields = line.split()
        if len(fields) < 5:
            continue
        local = fields[4]
        for pid in re.findall(r"pid=(\d+)", line):
            out.append((local, int(pid)))
    return out


def non_loopback_listeners(root: int) -> tuple[list, int]:
    """(listeners of ``root``'s process tree not on loopback, count of its listeners)."""
    pids = descendants(root)
    mine = [(addr, pid) for addr, pid in listeners() if pid in pids]
    bad = [(addr, pid) for addr, pid in mine if not addr.startswith(LOOPBACK)]
    return bad, len(mine)


def stop_group(proc: subprocess.Popen, timeout: float = 20.0) -> None:
    """SIGINT, then SIGKILL, to the process group of a process started with start_new_session."""
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(timeout)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            pass
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def group_gone(pgid: int, timeout: float = 20.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.2)
    return False
