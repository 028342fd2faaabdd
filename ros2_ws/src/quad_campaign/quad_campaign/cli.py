"""``campaign``: run an experiment campaign (``ros2 run quad_campaign campaign``, or
``scripts/run_campaign.sh``).

Exit codes: 0 every trial ok; 1 some trials failed after their retries (they are in the table
and the summary, and listed on stderr); 2 bad command line, campaign file or output folder
(nothing ran); 130 interrupted (finished trials kept; ``--resume`` continues).
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from .engine import DEFAULT_RETRIES, CampaignInterrupted, OutputExists, execute
from .spec import CampaignError, available_campaigns, load_campaign

EPILOG = """\
examples:
  campaign --list
  campaign smoke                               # embedded Ray on this machine's cores
  campaign paper_table4 --seeds 2 --workers 2 --output /tmp/t4
  campaign hamt_ablation --resume              # continue an interrupted run
  campaign my_grid.yaml --address 10.0.0.5:6379   # a running Ray cluster (ray start --head)
  campaign paper_sensitivity --dry-run         # validate and count the trials only

The output folder gets results.parquet and results.csv (one row per trial: parameters,
metrics, seed, status, error, attempts, wall time, Ray node id), summary.md (mean +- std,
95 % t-interval per cell, ratios, significance tests), the figures as PNG, and trials.jsonl
(the journal --resume reads). Default: runs/campaign-<name> under $QUADSTACK_ROOT (else the
current folder).
"""


def _default_output(name: str) -> Path:
    root = os.environ.get("QUADSTACK_ROOT")
    return (Path(root) if root else Path.cwd()) / "runs" / f"campaign-{name}"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="campaign",
                                description="Run an experiment campaign (quad_campaign) on Ray: an "
                                            "embedded instance on this machine's cores, or a cluster.",
                                epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("campaign", nargs="?", help="a bundled campaign name (see --list) or a campaign YAML path")
    p.add_argument("--list", action="store_true", help="list the bundled campaigns and exit")
    p.add_argument("--address", default=None,
                   help="join this Ray cluster (host:port; default: $RAY_ADDRESS, else an embedded "
                        "instance on this machine)")
    p.add_argument("--workers", type=int, default=None,
                   help="embedded: CPUs of the Ray instance (default: all cores); cluster: trials in "
                        "flight at most (default: cluster CPUs / CPUs per trial)")
    p.add_argument("--output", type=Path, default=None, help="output folder (default: runs/campaign-<name>)")
    p.add_argument("--resume", action="store_true",
                   help="keep the finished trials in the output folder and run only the missing ones")
    p.add_argument("--force", action="store_true", help="discard an earlier run in the output folder")
    p.add_argument("--seeds", type=int, default=None, help="override the campaign's seed count")
    p.add_argument("--retries", type=int, default=DEFAULT_RETRIES,
                   help="extra attempts of a failed or lost trial (default: %(default)s)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--dry-run", action="store_true", help="validate the campaign and print its trial count")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.list:
        for name, desc in available_campaigns().items():
            print(f"{name:<22} {desc}")
        return 0
    if not args.campaign:
        parser.print_usage(sys.stderr)
        print("campaign: error: give a campaign (a name from --list or a YAML path)", file=sys.stderr)
        return 2
    for flag in ("workers", "seeds"):
        v = getattr(args, flag)
        if v is not None and v < 1:
            print(f"campaign: error: --{flag} must be >= 1, got {v}", file=sys.stderr)
            return 2
    if args.retries < 0:
        print(f"campaign: error: --retries must be >= 0, got {args.retries}", file=sys.stderr)
        return 2
    try:
        camp = load_campaign(args.campaign, seeds=args.seeds)
    except CampaignError as err:
        print(f"campaign: error: {err}", file=sys.stderr)
        return 2
    trials = camp.trials()
    grid = len(camp.points())
    print(f"campaign {camp.name} ({camp.kind.name}): {grid} grid point(s), {camp.seed_count} seed(s), "
          f"{len(trials)} trial(s)", file=sys.stderr)
    if args.dry_run:
        return 0
    output = args.output or _default_output(camp.name)
    try:
        run = execute(camp, workers=args.workers, output=output, address=args.address,
                      resume=args.resume, retries=args.retries, progress=not args.quiet,
                      force=args.force, figures=not args.no_figures)
    except (OutputExists, ValueError) as err:
        print(f"campaign: error: {err}", file=sys.stderr)
        return 2
    except CampaignInterrupted as stop:
        r = stop.run
        print(f"campaign: interrupted after {r.ran} new trial(s) ({r.skipped} kept from before); "
              f"results so far in {output}; run again with --resume to finish", file=sys.stderr)
        return 130
    print(f"campaign {camp.name}: {run.ran} trial(s) run, {run.skipped} kept from before, "
          f"{run.failed} failed, {run.wall_time:.1f} s on {run.workers} worker(s) ({run.address or 'nothing to run'})"
          f" -> {output}", file=sys.stderr)
    if run.failed:
        for r in run.rows:
            if r["status"] != "ok":
                last = (r.get("error") or "").strip().splitlines()
                print(f"  trial {r['trial']} {r['status']} after {r['attempts']} attempt(s): "
                      f"{last[0] if last else ''}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
