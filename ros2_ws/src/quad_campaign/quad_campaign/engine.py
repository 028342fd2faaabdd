"""Run a campaign's trials on Ray: an embedded local instance by default, a cluster by address.

Engine facts (README "Engine" has the user view):

* **Embedded instance** (no ``address``, no ``RAY_ADDRESS``): ``ray.init`` with ``workers``
  CPUs (default: this machine's cores; at least the CPUs of the largest trial, 2 for a
  mission, while ``workers`` still caps the trials run at once), no dashboard, usage stats off, and
  ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` so that every Ray process binds to 127.0.0.1 (without
  it Ray binds to the machine's network address even on one node). It is shut down at the end.
* **Cluster** (``address`` or ``RAY_ADDRESS``): ``ray.init(address=...)`` joins it; ``workers``
  caps the trials in flight (default: the cluster's CPUs / the kind's ``num_cpus``). A trial
  that needs more CPUs than the largest node has is refused before anything is submitted.
* Each trial is one Ray task with the kind's ``num_cpus`` (scheduling strategy SPREAD on a
  cluster, so every node gets trials); the embedded driver keeps twice as many in flight as
  there are slots, so no worker idles between trials. Ray's own task retries are off
  (``max_retries=0``): the driver retries instead, up to ``retries`` more attempts, both for
  application errors (the trial raised; recorded with its traceback) and for lost tasks (the
  worker or its node died: ``WorkerCrashedError``, ``NodeDiedError``, ...), so that every
  failed attempt is recorded in ``failed_attempts`` with its node, which Ray's transparent
  retries would hide. A trial still failing after that keeps status ``error`` (or ``lost``);
  nothing is dropped.
* A worker's first trial of each kind is preceded by the kind's warm-up (imports and numba
  kernel loads, about 1 s; :attr:`TrialKind.warm_up`), outside the trial's ``wall_time``, so
  ``wall_time`` is the trial's alone (the first ones held that second).
* Results are appended to ``<output>/trials.jsonl`` (one JSON row per finished trial, flushed
  at once) as they arrive; results.parquet, results.csv, summary.md and the figures are written
  from it at the end, and also after an interrupt. ``resume`` keeps the journal's rows whose
  trial key (kind, parameters, seed, code version, input files) belongs to the campaign and
  whose status is ok, and runs the rest.
* SIGINT / SIGTERM stop the run cleanly: tasks in flight are cancelled, finished trials are
  kept and written out, the embedded instance is shut down, and :class:`CampaignInterrupted`
  is raised (the CLI exits 130).
"""
from __future__ import annotations

import json
import math
import os
import signal
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .spec import Campaign, Trial, load_campaign
from .trials import get_kind

__all__ = ["run", "execute", "session", "CampaignRun", "CampaignInterrupted", "OutputExists", "Progress",
           "JOURNAL", "read_journal", "embedded_ray_env"]

JOURNAL = "trials.jsonl"
DEFAULT_RETRIES = 2
_BLAS_THREADS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


class CampaignInterrupted(KeyboardInterrupt):
    """The run was stopped by SIGINT/SIGTERM; ``run`` holds what finished."""

    def __init__(self, run: "CampaignRun") -> None:
        super().__init__("campaign interrupted")
        self.run = run


class OutputExists(FileExistsError):
    """The output folder holds another run and neither resume nor force was given."""


@dataclass
class CampaignRun:
    """What :func:`execute` did: the table (``pyarrow.Table``), counts and times."""

    campaign: Campaign
    table: Any
    rows: list
    wall_time: float
    ran: int = 0
    skipped: int = 0
    failed: int = 0
    interrupted: bool = False
    workers: int = 0
    address: str = ""
    output: Path | None = None
    files: list = field(default_factory=list)
    #: s spent starting (or joining) Ray and shutting it down, inside ``wall_time``.
    startup_time: float = 0.0
    shutdown_time: float = 0.0


# --- the task ----------------------------------------------------------------------------------
#: Trial kinds this worker process has warmed (:func:`_trial_task`).
_WARM: set = set()


def _warm(kind_name: str) -> None:
    """Run the kind's warm-up once per process; a failure is left to the trial to report."""
    if kind_name in _WARM:
        return
    _WARM.add(kind_name)
    try:
        get_kind(kind_name).warm_up()
    except Exception:  # the trial itself reports what is wrong
        pass


def _trial_task(kind_name: str, params: dict, seed: int) -> dict:
    """One trial inside a Ray worker: the metrics, or the error, never an exception.

    A worker's first trial of a kind first runs the kind's ``warm_up`` (imports and numba
    kernel loads, about 1 s), outside the trial's ``wall_time``. (Ray's
    ``worker_process_setup_hook`` would do it as the worker starts, but a job with a runtime
    environment cannot use the workers Ray starts ahead of time: its first tasks then waited
    1.1 s longer for new workers, measured here.) A failed warm-up is left to the trial.
    """
    import ray

    _warm(kind_name)
    t0 = time.perf_counter()
    node = ray.get_runtime_context().get_node_id()
    try:
        metrics = get_kind(kind_name).run(params, seed)
        return {"ok": True, "metrics": metrics, "wall_time": time.perf_counter() - t0,
                "node_id": node}
    except Exception as exc:  # the trial's own failure: recorded, retried by the driver
        tb = traceback.format_exception(type(exc), exc, exc.__traceback__)
        return {"ok": False, "error": f"{type(exc).__name__}: {exc}\n" + "".join(tb[-6:]),
                "wall_time": time.perf_counter() - t0, "node_id": node}


_REMOTE = None


def _remote():
    global _REMOTE
    if _REMOTE is None:
        import ray

        _REMOTE = ray.remote(max_retries=0)(_trial_task)
    return _REMOTE


# --- progress ----------------------------------------------------------------------------------
class Progress:
    """Trials done / failed / rate / ETA on ``stream``: a redrawn bar on a terminal, a line per
    ~10 % otherwise (logs, CI)."""

    def __init__(self, total: int, skipped: int = 0, stream=None, enabled: bool = True,
                 label: str = "campaign") -> None:
        self.total = total
        self.skipped = skipped
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled and total > 0
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.label = label
        self.t0 = time.perf_counter()
        self.last_draw = 0.0
        self.next_decile = 1
        self.done = skipped
        self.failed = 0

    def text(self) -> str:
        elapsed = time.perf_counter() - self.t0
        new = self.done - self.skipped
        rate = new / elapsed if elapsed > 0 else 0.0
        remaining = self.total - self.done
        eta = remaining / rate if rate > 0 else math.inf
        eta_s = "--:--" if not math.isfinite(eta) else time.strftime("%H:%M:%S", time.gmtime(eta))
        width = 28
        fill = int(width * self.done / self.total) if self.total else width
        return (f"[{self.label}] [{'#' * fill}{'.' * (width - fill)}] {self.done}/{self.total} done, "
                f"{self.failed} failed, {rate:.2f} trials/s, ETA {eta_s}")

    def update(self, done: int, failed: int, force: bool = False) -> None:
        self.done, self.failed = done, failed
        if not self.enabled:
            return
        now = time.perf_counter()
        if self.tty:
            if force or now - self.last_draw > 0.2 or done == self.total:
                self.stream.write("\r" + self.text())
                self.stream.flush()
                self.last_draw = now
        else:
            while self.next_decile <= 10 and done >= self.total * self.next_decile / 10:
                self.stream.write(self.text() + "\n")
                self.stream.flush()
                self.next_decile += 1

    def close(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()


# --- journal -----------------------------------------------------------------------------------
def read_journal(output: str | os.PathLike) -> list[dict]:
    """Rows of ``<output>/trials.jsonl`` (a torn last line from a hard kill is skipped)."""
    path = Path(output) / JOURNAL
    if not path.is_file():
        return []
    rows = []
    with path.open(encoding="utf-8") as fh:
        for line in fh:
            line = line.strip()
            if not line:
                continue
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return rows


class _Journal:
    def __init__(self, output: Path | None) -> None:
        self.fh = None
        if output is not None:
            output.mkdir(parents=True, exist_ok=True)
            self.fh = (output / JOURNAL).open("a", encoding="utf-8")

    def write(self, row: dict) -> None:
        if self.fh is not None:
            self.fh.write(json.dumps(row, default=_json_default) + "\n")
            self.fh.flush()
            os.fsync(self.fh.fileno())

    def close(self) -> None:
        if self.fh is not None:
            self.fh.close()


def _json_default(value):
    if hasattr(value, "item"):
        return value.item()
    if isinstance(value, tuple):
        return list(value)
    return str(value)


def _prepare_output(output: Path | None, resume: bool, force: bool) -> None:
    if output is None:
        return
    if output.exists() and not output.is_dir():
        raise OutputExists(f"{output} exists and is not a folder")
    journal = output / JOURNAL
    if journal.exists() and not resume:
        if not force:
            raise OutputExists(f"{output} holds the results of an earlier run; give --resume to "
                               "continue it or --force to start over")
        for name in (JOURNAL, "results.parquet", "results.csv", "summary.md"):
            (output / name).unlink(missing_ok=True)
        for png in output.glob("*.png"):
            png.unlink()


# --- Ray ---------------------------------------------------------------------------------------
def embedded_ray_env() -> dict:
    """Environment of an embedded (single-node, loopback-only) Ray instance and its workers."""
    env = {"RAY_USAGE_STATS_ENABLED": "0", "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}
    for var in _BLAS_THREADS:
        env[var] = os.environ.get(var, "1")
    return env


def _start_ray(address: str | None, workers: int | None, min_cpus: float = 1.0):
    """(started_here, address text, cpus) after connecting to or starting Ray."""
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    embedded = not address and "ray" not in sys.modules
    if embedded:
        # Ray reads this when it is imported (ray_constants): set it first. Workers inherit it.
        os.environ.update(embedded_ray_env())
    import ray

    if ray.is_initialized():
        return False, "existing", ray.cluster_resources().get("CPU", 1.0)
    if address:
        ray.init(address=address, log_to_driver=False, logging_level="WARNING")
        return True, address, ray.cluster_resources().get("CPU", 1.0)
    if not embedded:
        # Ray was imported before this call (by the caller): its import-time switch was read
        # already, so set it for this process too; the workers read the environment.
        from ray._private import ray_constants

        os.environ.update(embedded_ray_env())
        ray_constants.ENABLE_RAY_CLUSTER = False
    # A trial that needs more CPUs than --workers (a mission: 2) still fits; --workers then
    # only limits how many trials run at once.
    cpus = max(int(workers) if workers else (os.cpu_count() or 1), math.ceil(min_cpus))
    # Ray's processes (GCS, raylet, and the workers the raylet starts) inherit the signal mask
    # of the thread that starts them: with SIGINT blocked a Ctrl-C in the terminal, which
    # signals the whole foreground process group, reaches only this driver, which then shuts
    # the instance down in order (a raylet killed by the same Ctrl-C crashed the driver's exit).
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT}) if threading_main() else None
    try:
        # address="local": always a new instance, never a cluster `ray start` left running.
        ray.init(address="local", num_cpus=cpus, include_dashboard=False, log_to_driver=False,
                 logging_level="WARNING", object_store_memory=200 * 1024 * 1024)
    finally:
        if blocked is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
    return True, "embedded", float(cpus)


# --- the run -----------------------------------------------------------------------------------
def _row(trial: Trial, status: str, metrics: dict, error: str, attempts: int,
         failed_attempts: list, wall_time: float, node_id: str) -> dict:
    from .trials import code_version

    return {"trial": trial.trial, "trial_key": trial.key, "kind": trial.kind, "point": trial.point,
            "seed_index": trial.seed_index, "seed": trial.seed, "status": status,
            "error": error, "attempts": attempts, "failed_attempts": list(failed_attempts),
            "wall_time": wall_time, "node_id": node_id, "code_version": code_version(trial.kind),
            "labels": dict(trial.labels), "params": dict(trial.params), "metrics": dict(metrics)}


def execute(campaign: Campaign | str | os.PathLike, workers: int | None = None,
            output: str | os.PathLike | None = None, address: str | None = None,
            resume: bool = False, seeds: int | None = None, retries: int = DEFAULT_RETRIES,
            progress: bool = True, force: bool = False, figures: bool = True,
            stream=None) -> CampaignRun:
    """Run a campaign (a :class:`Campaign`, a path or a bundled name); see the module docstring.

    ``workers``: CPUs of the embedded instance / trials in flight on a cluster; ``output``:
    folder for the journal and results (None: nothing written); ``address``: a Ray cluster
    (default ``RAY_ADDRESS``, else embedded); ``seeds``: override the seed count; ``retries``:
    extra attempts of a failed trial.
    """
    from .results import rows_to_table, write_outputs

    camp = campaign if isinstance(campaign, Campaign) else load_campaign(campaign)
    if seeds is not None:
        camp = camp.with_seeds(seeds)
    if workers is not None and int(workers) < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if int(retries) < 0:
        raise ValueError(f"retries must be >= 0, got {retries}")
    address = address or os.environ.get("RAY_ADDRESS") or None
    out = Path(output) if output is not None else None
    _prepare_output(out, resume, force)
    trials = camp.trials()
    by_key = {t.key: t for t in trials}
    kept = {}
    if resume and out is not None:
        for r in read_journal(out):
            t = by_key.get(r.get("trial_key"))
            if t is not None and r.get("status") == "ok":
                r.update(trial=t.trial, point=t.point, seed_index=t.seed_index, labels=t.labels)
                kept[t.key] = r
    todo = [t for t in trials if t.key not in kept]
    stream = stream if stream is not None else sys.stderr
    bar = Progress(len(trials), skipped=len(kept), stream=stream, enabled=progress, label=camp.name)
    t0 = time.perf_counter()
    finished: dict[str, dict] = {}
    interrupted = False
    started = False
    startup = shutdown = 0.0
    cpus = 0.0
    addr_text = ""
    journal = _Journal(out)
    pending = {}
    stop_signals = (signal.SIGINT, signal.SIGTERM)
    old_handlers = {sig: signal.getsignal(sig) for sig in stop_signals}

    def _on_stop(signum, frame):
        raise KeyboardInterrupt

    try:
        if threading_main():
            # Also when started with SIGINT ignored (a background job of a script, a test
            # runner's worker): a stop request must stop the run.
            for sig in stop_signals:
                signal.signal(sig, _on_stop)
        if todo:
            import ray

            t_start = time.perf_counter()
            started, addr_text, cpus = _start_ray(address, workers, camp.kind.num_cpus)
            startup = time.perf_counter() - t_start
            largest = max((n.get("Resources", {}).get("CPU", 0.0) for n in ray.nodes() if n.get("Alive")),
                          default=0.0)
            if largest < camp.kind.num_cpus:
                raise ValueError(f"trials of kind {camp.kind.name} need {camp.kind.num_cpus:g} CPUs; the "
                                 f"largest Ray node has {largest:g}: Ray would wait for ever")
            slots = max(1, int(cpus // camp.kind.num_cpus)) if cpus else 1
            # The embedded instance has exactly the CPUs --workers asked for, so Ray itself caps
            # the trials running at once and the driver keeps one more queued per slot: a worker
            # that finishes starts its next trial at once instead of waiting for the driver's
            # round trip (1 -> 2 workers scaled 1.1x without it). On a cluster --workers is the
            # cap on trials in flight (the cluster may have many more CPUs).
            if addr_text == "embedded" or not workers:
                in_flight = 2 * slots
            else:
                in_flight = int(workers)
            # On a cluster, SPREAD hands the trials to every node instead of packing them onto
            # the driver's node first.
            strategy = "DEFAULT" if addr_text == "embedded" else "SPREAD"
            remotes = {k.name: _remote().options(num_cpus=k.num_cpus, scheduling_strategy=strategy)
                       for k in camp.kind.kinds}
            queue = list(todo)
            queue.reverse()
            attempts: dict[str, int] = {}
            failures: dict[str, list] = {}
            failed = 0
            bar.update(len(kept), 0, force=True)

            def submit(trial: Trial) -> None:
                attempts[trial.key] = attempts.get(trial.key, 0) + 1
                pending[remotes[trial.kind].remote(trial.kind, trial.params, trial.seed)] = trial

            while queue or pending:
                while queue and len(pending) < in_flight:
                    submit(queue.pop())
                ready, _ = ray.wait(list(pending), num_returns=1, timeout=0.5)
                for ref in ready:
                    trial = pending.pop(ref)
                    try:
                        res = ray.get(ref)
                        lost = None
                    except Exception as exc:  # the task never returned: worker or node lost
                        res, lost = None, exc
                    n = attempts[trial.key]
                    if res is not None and res["ok"]:
                        row = _row(trial, "ok", res["metrics"], "", n,
                                   failures.get(trial.key, []), res["wall_time"], res["node_id"])
                    else:
                        if lost is not None:
                            what = f"attempt {n}: lost ({type(lost).__name__}): {str(lost).strip()[:500]}"
                            status, node, wall = "lost", "", math.nan
                            error = f"{type(lost).__name__}: {str(lost).strip()[:2000]}"
                        else:
                            what = f"attempt {n} on node {res['node_id']}: {res['error'].splitlines()[0]}"
                            status, node, wall = "error", res["node_id"], res["wall_time"]
                            error = res["error"]
                        failures.setdefault(trial.key, []).append(what)
                        if n <= int(retries):
                            submit(trial)
                            continue
                        row = _row(trial, status, {}, error, n,
                                   failures[trial.key], wall, node)
                        failed += 1
                    finished[trial.key] = row
                    journal.write(row)
                    bar.update(len(kept) + len(finished), failed)
            bar.update(len(kept) + len(finished), failed, force=True)
    except KeyboardInterrupt:
        # The trials in flight are dropped with their workers when the instance shuts down
        # (a joined cluster keeps its workers: cancel them there).
        interrupted = True
        if pending and addr_text not in ("", "embedded"):
            import ray

            for ref in list(pending):
                try:
                    ray.cancel(ref)
                except Exception:  # already finished or its node is gone
                    pass
    finally:
        if threading_main():
            for sig, handler in old_handlers.items():
                signal.signal(sig, handler)
        journal.close()
        bar.close()
        t_stop = time.perf_counter()
        if started:
            import ray

            try:
                ray.shutdown()
            except KeyboardInterrupt:  # a second Ctrl-C while shutting down: shut down anyway
                ray.shutdown()
        shutdown = time.perf_counter() - t_stop
    wall = time.perf_counter() - t0
    rows = list(kept.values()) + list(finished.values())
    table = rows_to_table(camp, rows)
    n_workers = int(workers) if workers else int(cpus)
    run_info = CampaignRun(campaign=camp, table=table, rows=rows, wall_time=wall,
                           ran=len(finished), skipped=len(kept),
                           failed=sum(1 for r in finished.values() if r["status"] != "ok"),
                           interrupted=interrupted, workers=n_workers, address=addr_text, output=out,
                           startup_time=startup, shutdown_time=shutdown)
    if out is not None:
        run_info.files = write_outputs(camp, table, out, wall_time=wall, workers=n_workers,
                                       figures=figures and not interrupted)
    if interrupted:
        raise CampaignInterrupted(run_info)
    return run_info


class session:
    """Keep one Ray instance for several :func:`execute` calls (a tuning loop that runs many
    small campaigns): ``with session(workers=2): execute(a); execute(b)``. Starts the embedded
    instance (or joins ``address`` / ``RAY_ADDRESS``) unless Ray is already initialised, and shuts
    down only what it started."""

    def __init__(self, workers: int | None = None, address: str | None = None) -> None:
        self.workers = workers
        self.address = address or os.environ.get("RAY_ADDRESS") or None
        self.started = False

    def __enter__(self) -> "session":
        self.started, self.kind, self.cpus = _start_ray(self.address, self.workers)
        return self

    def __exit__(self, *exc) -> None:
        if self.started:
            import ray

            ray.shutdown()


def threading_main() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def run(campaign: Campaign | str | os.PathLike, workers: int | None = None,
        output: str | os.PathLike | None = None, **options):
    """Run a campaign and return its results table (``pyarrow.Table``, one row per trial).

    The Python API the benchmarks use: ``quad_campaign.run("smoke", workers=2)``; options as
    :func:`execute` (address, resume, seeds, retries, progress, force, figures).
    """
    return execute(campaign, workers=workers, output=output, **options).table
