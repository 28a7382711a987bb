"""Planning time of the 2-dof tasks: check, analyse (per stage), solve, FCL queries.

For each task: the median over ``--repeats`` runs (in this process, after one warm-up run)
of ``load_task`` + ``check_start`` (the ``check`` step), ``analyse`` with its stage
timings, and ``solve``; the FCL queries of the contact space and their rate (queries per
second of contact-space time); then the same at finer grid resolutions to show how the
cost grows; then, unless ``--no-cli``, the wall time of a fresh ``pfplan plan TASK``
process (imports included). No assertions: it prints a table and, with ``--json``,
writes the figures.

    .venv/bin/python bench/plan_2d.py [--repeats 5] [--resolutions 0.25,0.125] [--json out.json]

The pipeline is deterministic; ``--seed`` seeds numpy's global generator anyway and is
recorded.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from pfplan.fcl_scene import check_start
from pfplan.pipeline import analyse, solve
from pfplan.spec import load_task

ROOT = Path(__file__).resolve().parents[1]
TASKS = [ROOT / "tasks" / "block_corner_2d.yaml", ROOT / "tasks" / "peg_hole_2d.yaml"]
STAGES = ("contact_space", "partition", "cgraph", "operators", "plan")
#: the issue's target: each 2-dof task plans in under this many seconds
TARGET_S = 2.0


def run_once(path: Path, resolution: float | None) -> dict:
    """One check + analyse + solve of a task; seconds per step and counts."""
    t0 = time.perf_counter()
    task = load_task(path)
    check_start(task)
    t1 = time.perf_counter()
    an = analyse(task, resolution)
    t2 = time.perf_counter()
    sol = solve(an)
    t3 = time.perf_counter()
    part = an.partition
    return {"check": t1 - t0, "analyse": t2 - t1, "solve": t3 - t2, "total": t3 - t0,
            **{k: an.timings[k] for k in STAGES},
            "fcl_queries": an.cs.fcl_queries, "cells": int(part.sp_grid.size),
            "grid": list(part.sp_grid.shape), "sps": len(part.sps), "states": len(part.states),
            "cgraph_edges": an.cgraph.number_of_edges(), "solution_states": len(sol.states),
            "resolution": resolution if resolution is not None else task.planning.resolution}


def median_of(path: Path, resolution: float | None, repeats: int) -> dict:
    """Median (per field) of ``repeats`` runs after one warm-up run."""
    run_once(path, resolution)
    runs = [run_once(path, resolution) for _ in range(repeats)]
    out = dict(runs[0])
    for k in ("check", "analyse", "solve", "total", *STAGES):
        out[k] = statistics.median(r[k] for r in runs)
    out["fcl_rate"] = out["fcl_queries"] / out["contact_space"]
    out["total_max"] = max(r["total"] for r in runs)
    return out


def cli_wall(path: Path, repeats: int) -> float:
    """Median wall time (s) of a fresh ``pfplan plan TASK`` process."""
    exe = Path(sys.executable).with_name("pfplan")
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run([str(exe), "plan", str(path)], check=True, capture_output=True)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _commit() -> str:
    """The git commit of the checkout, with ``+dirty`` when ``pfplan/`` has local changes."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "pfplan"], cwd=ROOT, capture_output=True,
                               text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--resolutions", default="0.25,0.125", help="grid cells as fractions of U, comma separated")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-cli", action="store_true", help="skip the fresh-process timing")
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args(argv)
    np.random.seed(args.seed)
    machine = {"nproc": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform(),
               "processor": platform.processor() or platform.machine(),
               "load_average_1min": os.getloadavg()[0]}
    commit = _commit()
    print(f"{machine['nproc']} cores, Python {machine['python']}, {machine['platform']}, "
          f"load {machine['load_average_1min']:.2f}; commit {commit}; "
          f"median of {args.repeats} (after a warm-up), seed {args.seed}")
    results = {"date": time.strftime("%Y-%m-%d"), "commit": commit, "machine": machine,
               "repeats": args.repeats, "seed": args.seed, "tasks": {}}

    print(f"\n{'task':16s} {'check':>6s} {'cspace':>7s} {'part':>6s} {'cgraph':>6s} {'ops':>6s} {'analyse':>7s} "
          f"{'solve':>6s} {'total':>6s} {'FCL q':>7s} {'q/s':>7s}  states  target<{TARGET_S:g}s")
    for path in TASKS:
        r = median_of(path, None, args.repeats)
        results["tasks"][path.stem] = {"default": r}
        ok = "met" if r["total"] < TARGET_S else "MISSED"
        print(f"{path.stem:16s} {r['check']:6.3f} {r['contact_space']:7.3f} {r['partition']:6.3f} "
              f"{r['cgraph']:6.3f} {r['operators']:6.3f} {r['analyse']:7.3f} {r['solve']:6.3f} {r['total']:6.3f} "
              f"{r['fcl_queries']:7d} {r['fcl_rate']:7.0f}  {r['states']:6d}  {ok}")

    resolutions = [float(x) for x in args.resolutions.split(",") if x]
    print(f"\n{'task':16s} {'res/U':>6s} {'grid':>9s} {'cells':>7s} {'cspace':>7s} {'part':>6s} {'cgraph':>6s} "
          f"{'ops':>6s} {'total':>6s} {'FCL q':>7s}  SPs states")
    for path in TASKS:
        rows = results["tasks"][path.stem].setdefault("resolutions", {})
        for res in resolutions:
            r = median_of(path, res, args.repeats)
            rows[str(res)] = r
            grid = "x".join(map(str, r["grid"]))
            print(f"{path.stem:16s} {res:6.3f} {grid:>9s} {r['cells']:7d} {r['contact_space']:7.3f} "
                  f"{r['partition']:6.3f} {r['cgraph']:6.3f} {r['operators']:6.3f} {r['total']:6.3f} "
                  f"{r['fcl_queries']:7d}  {r['sps']:3d} {r['states']:6d}")

    if not args.no_cli:
        print(f"\nfresh process `pfplan plan TASK` (imports included), median of {args.repeats}:")
        for path in TASKS:
            wall = cli_wall(path, args.repeats)
            results["tasks"][path.stem]["cli_wall"] = wall
            print(f"  {path.stem:16s} {wall:6.2f} s  {'met' if wall < TARGET_S else 'MISSED'} (<{TARGET_S:g} s)")

    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
        print(f"\nwritten to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
