"""Paired comparison of the planner's three modes against the position and spiral baselines (issue 11).

Plain script, fixed seed:

    .venv/bin/python bench/compare.py [--trials 100] [--sweep-trials 30] [--sweep 0.5,1,2] [--seed 1]
                                      [--jobs 2] [--tasks T1,T2] [--sweep-tasks T1] [--json out/compare.json]
                                      [--figures docs]

For each task: ``--trials`` paired trials of every mode and baseline at the task's own
uncertainty, then ``--sweep-trials`` paired trials at each factor of the position
uncertainty (planned afresh at each). Prints the tables of ``pfplan compare`` and the wall
time of each part; writes ``docs/compare_<task>.png`` and ``docs/compare_<task>_sweep.png``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from models.comparison import run_comparison  # noqa: E402
from models.runner import operators_for  # noqa: E402
from pfplan.cache import analyse_cached  # noqa: E402
from pfplan.figures import draw_comparison  # noqa: E402
from pfplan.pipeline import analyse  # noqa: E402
from pfplan.report import comparison_table  # noqa: E402
from pfplan.spec import MODES, load_task  # noqa: E402
from pfplan.trials import BASELINES  # noqa: E402

TASKS = ["tasks/peg_hole_2d.yaml", "tasks/chamfer_slot_2d.yaml", "tasks/peg_hole_3dof.yaml"]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--sweep-trials", type=int, default=30)
    ap.add_argument("--sweep", default="0.5,1,2", help="factors of the position uncertainty ('' for none)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--tasks", default=",".join(TASKS))
    ap.add_argument("--sweep-tasks", default=None,
                    help="the tasks (of --tasks) that get the sweep (default: all; '' for none)")
    ap.add_argument("--json")
    ap.add_argument("--figures", default=str(ROOT / "docs"), help="folder of the PNGs ('' for none)")
    args = ap.parse_args()
    modes = [*MODES, *BASELINES]
    sweep_tasks = set(args.tasks.split(",") if args.sweep_tasks is None else filter(None, args.sweep_tasks.split(",")))
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True).stdout.strip() or None
    if args.figures:
        Path(args.figures).mkdir(parents=True, exist_ok=True)  # before the first hour of trials, not after
    docs = []
    for task_path in args.tasks.split(","):
        task = load_task(ROOT / task_path)
        stem = Path(task_path).stem
        an, _ = analyse_cached(task)

        def ops(a):
            return operators_for(a, None)

        t0 = time.perf_counter()
        doc = run_comparison(task, ops, modes, args.trials, args.seed, an=an, jobs=args.jobs)
        doc["wall_seconds"] = time.perf_counter() - t0
        doc["commit"] = commit
        print(f"\n{comparison_table(doc)}\nwall time {doc['wall_seconds']:.0f} s", flush=True)
        docs.append(doc)
        if args.json:  # after each part, so a long run interrupted keeps what it measured
            Path(args.json).write_text(json.dumps(docs, indent=1) + "\n")
        if args.figures:
            draw_comparison(doc, Path(args.figures) / f"compare_{stem}.png")
        if args.sweep and args.sweep_trials > 0 and task_path in sweep_tasks:
            factors = [float(x) for x in args.sweep.split(",")]
            t0 = time.perf_counter()
            sw = run_comparison(task, ops, modes, args.sweep_trials, args.seed, sweep=("position", factors),
                                analyse=analyse, jobs=args.jobs)
            sw["wall_seconds"] = time.perf_counter() - t0
            sw["commit"] = commit
            print(f"\n{comparison_table(sw)}\nwall time {sw['wall_seconds']:.0f} s", flush=True)
            for miss in sw["no_plan"]:
                print(f"no plan at {miss['sweep']}: {miss['reason']}")
            docs.append(sw)
            if args.json:
                Path(args.json).write_text(json.dumps(docs, indent=1) + "\n")
            if args.figures:
                draw_comparison(sw, Path(args.figures) / f"compare_{stem}_sweep.png")
    if args.json:
        Path(args.json).write_text(json.dumps(docs, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
