"""Planner trials for the benchmarks, run by the campaign engine (quad_campaign's Python API).

The benchmarks (``bench_planner.py``, ``best_known.py``, ``tune_planner.py``) describe their
plans as a campaign -- labelled parameter cases x maps x seeds of the ``plan`` trial kind --
and get one flat row per plan back, so there is one trial loop in the project (Ray's, local
by default, a cluster with ``RAY_ADDRESS``), not one per script.
"""
from __future__ import annotations

import os
from typing import Iterable, Mapping

BENCH_DIR = os.path.dirname(os.path.abspath(__file__))


def importable_in_workers() -> None:
    """Put this folder on the workers' PYTHONPATH (before Ray starts): plug-in optimisers such as
    ``pyswarms_plugin:pyswarms_gbest`` are imported by the trial in the worker process (the
    scripts themselves run from this folder, which python puts first on their import path)."""
    paths = os.environ.get("PYTHONPATH", "").split(os.pathsep)
    if BENCH_DIR not in paths:
        os.environ["PYTHONPATH"] = os.pathsep.join([BENCH_DIR] + [p for p in paths if p])


def plan_campaign(name: str, cases: Mapping[str, Mapping], maps: Iterable[str], seeds: int, seed0: int = 0,
                  settings: Mapping | None = None):
    """A :class:`quad_campaign.Campaign` of ``plan`` trials: factor ``case`` (label -> plan
    parameters: algorithm, budget, config fields) crossed with factor ``map`` (map specs), seeds
    ``seed0 .. seed0 + seeds - 1`` at every grid point (common random numbers)."""
    from quad_campaign.spec import campaign_from_dict

    data = {"description": name, "kind": "plan", "settings": dict(settings or {}),
            "factors": {"map": list(maps), "case": {"cases": {k: dict(v) for k, v in cases.items()}}},
            "seeds": {"count": int(seeds), "base": int(seed0)},
            "metrics": ["cost", "length", "success"]}
    return campaign_from_dict(data, source=f"<{name}>", name=name)


def flat(rows: list[dict]) -> list[dict]:
    """Engine rows as flat dicts: ``case``, ``map``, ``seed``, ``status``, ``error``, the
    parameters and the metrics (``convergence`` a list)."""
    out = []
    for r in rows:
        d = dict(r["params"])
        d.update(r["metrics"])
        d.update(case=r["labels"]["case"], map=r["labels"]["map"], seed=int(r["seed"]),
                 status=r["status"], error=r["error"] or d.get("error_code", ""), wall_time=r["wall_time"])
        out.append(d)
    return out


def run_plans(name: str, cases: Mapping[str, Mapping], maps: Iterable[str], seeds: int, seed0: int = 0,
              workers: int | None = None, settings: Mapping | None = None, progress: bool = True) -> list[dict]:
    """Run :func:`plan_campaign` on the campaign engine; flat rows in trial order (grid point,
    then seed). Raises RuntimeError if a trial failed every attempt (the engine's error text)."""
    import quad_campaign

    importable_in_workers()
    camp = plan_campaign(name, cases, maps, seeds, seed0, settings)
    run = quad_campaign.execute(camp, workers=workers, output=None, progress=progress, figures=False)
    if run.interrupted:
        raise KeyboardInterrupt
    rows = flat(run.rows)
    bad = [r for r in rows if r["status"] != "ok"]
    if bad:
        raise RuntimeError(f"{len(bad)} of {len(rows)} plans failed in the engine; first: {bad[0]['error']}")
    return rows
