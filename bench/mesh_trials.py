"""Trials of the mesh peg-in-hole plan per control mode (issue 10), one line per trial as it ends.

Plain script, fixed seed; the trials are those of ``pfplan simulate TASK --plan PLAN --mode M
--trials N --seed S`` (the same draws, executor and judge: :func:`models.runner.run_one` on
:func:`pfplan.trials.draw_trial`), run one after another in this process, with each trial's
wall time and each of its re-plans timed:

    .venv/bin/python bench/mesh_trials.py --plan out/mesh.plan.json [--modes damping,stiffness,hybrid]
                                          [--trials 100] [--first 0] [--seed 1] [--json out/mesh_trials.json]

Prints per trial: success, reason, simulated and wall seconds, re-plans and the wall time of
each ``solve`` the executor called; then the summary table per mode (``pfplan simulate``'s).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import pfplan.run_operators as run_operators  # noqa: E402
from models.runner import operators_for, run_one  # noqa: E402
from pfplan.cache import analyse_cached  # noqa: E402
from pfplan.plan_io import read_plan  # noqa: E402
from pfplan.report import results_table  # noqa: E402
from pfplan.spec import load_task  # noqa: E402
from pfplan.trials import draw_trial, summarise  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--task", default="tasks/mesh_peg_hole.yaml")
    ap.add_argument("--plan", required=True)
    ap.add_argument("--modes", default="damping,stiffness,hybrid")
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--first", type=int, default=0, help="index of the first trial")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json")
    args = ap.parse_args()
    task = load_task(ROOT / args.task)
    an, _ = analyse_cached(task)
    ops = operators_for(an, read_plan(args.plan, task), args.plan)

    solve_times: list[float] = []
    solve = run_operators.solve

    def timed_solve(*a, **kw):
        t0 = time.perf_counter()
        try:
            return solve(*a, **kw)
        finally:
            solve_times.append(time.perf_counter() - t0)

    run_operators.solve = timed_solve
    docs = []
    for mode in args.modes.split(","):
        records = []
        t_mode = time.perf_counter()
        for i in range(args.first, args.first + args.trials):
            solve_times.clear()
            t0 = time.perf_counter()
            rec, _ = run_one(an, ops, mode, draw_trial(task, args.seed, i))
            rec["replan_seconds"] = list(solve_times)
            records.append(rec)
            print(f"{mode} trial {i}: {'ok' if rec['success'] else 'FAIL'} {rec['reason'] or ''} "
                  f"sim {rec['sim_time']:.2f} s wall {time.perf_counter() - t0:.1f} s replans {rec['replans']} "
                  f"({', '.join(f'{s:.1f}' for s in solve_times)} s) escapes {rec['loop_escapes']}", flush=True)
        doc = summarise(task, mode, args.seed, records)
        doc["wall_seconds"] = time.perf_counter() - t_mode
        docs.append(doc)
        print(results_table([doc]), f"\nwall time {doc['wall_seconds']:.0f} s", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(docs, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
