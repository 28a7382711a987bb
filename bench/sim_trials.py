"""Monte Carlo success of the shipped 2-dof plans under each control mode (issue acceptance).

Plain script, fixed seed:  .venv/bin/python bench/sim_trials.py [--trials 100] [--seed 1] [--json out.json]
Prints one table per task (success, time to goal, peak force, replans, real-time factor).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from models.runner import operators_for, run_trials  # noqa: E402
from pfplan.report import results_table  # noqa: E402
from pfplan.pipeline import analyse  # noqa: E402
from pfplan.spec import MODES, load_task  # noqa: E402

TASKS = ["tasks/block_corner_2d.yaml", "tasks/peg_hole_2d.yaml"]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json")
    ap.add_argument("--tasks", default=",".join(TASKS))
    args = ap.parse_args()
    out = []
    for task_path in args.tasks.split(","):
        an = analyse(load_task(ROOT / task_path))
        ops = operators_for(an, None)
        results = []
        for mode in MODES:
            t0 = time.perf_counter()
            r = run_trials(an, ops, mode, args.trials, args.seed)
            r["wall_seconds"] = time.perf_counter() - t0
            r["failed_runs"] = [x for x in r.pop("runs") if not x["success"]]
            results.append(r)
        print(f"\n{an.task.name}: {args.trials} trials per mode, seed {args.seed}")
        print(results_table(results), flush=True)
        out.extend(results)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
