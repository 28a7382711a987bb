"""The baselines on the 6-dof tasks (issues 9 and 11): spiral search and position control, paired trials.

The planner does not plan six dofs yet, so ``pfplan compare`` cannot run these tasks; the baselines
need no plan: their nominal goal and insertion direction come from the task's geometry
(:class:`models.baselines.BaselineTarget`, :mod:`pfplan.nominal`). Trial k of each baseline gets
the draw ``draw_trial(task, seed, k)`` (offsets in all six dofs, F/T bias and noise, start), as in
``pfplan compare``. Prints, per task and baseline, the successes with the 95 % Wilson interval,
the failure reasons, the mean time to goal, the real-time factor, and McNemar's exact test between
the two baselines.

    .venv/bin/python bench/baselines_6dof.py [--tasks peg_hole_6dof,cube_corner_6dof] [--modes spiral,position]
                                             [--trials 20] [--seed 1] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from models.baselines import BaselineTarget, run_baseline_trial  # noqa: E402
from pfplan.spec import load_task  # noqa: E402
from pfplan.stats import pairs, row  # noqa: E402
from pfplan.trials import draw_trial, summarise  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default="peg_hole_6dof,cube_corner_6dof")
    ap.add_argument("--modes", default="spiral,position")
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", default=None, help="write the summaries (rows, pairs, per-trial records)")
    args = ap.parse_args(argv)
    doc = []
    for name in args.tasks.split(","):
        task = load_task(ROOT / "tasks" / f"{name}.yaml")
        target = BaselineTarget.of(task)
        print(f"{name}: nominal goal {target.goal.round(5).tolist()}, insertion {target.insertion.round(3).tolist()}")
        summaries = []
        for mode in args.modes.split(","):
            wall0 = time.perf_counter()
            records = [run_baseline_trial(target, mode, draw_trial(task, args.seed, i)) for i in range(args.trials)]
            s = summarise(task, mode, args.seed, records)
            summaries.append(s)
            r = row(s)
            t = s["time_to_goal"]["mean"]
            print(f"  {mode:9s} {r['successes']:3d}/{r['trials']:<3d} rate {r['success_rate']:.2f} "
                  f"[{r['ci'][0]:.2f}, {r['ci'][1]:.2f}]  time to goal {'-' if t is None else f'{t:.2f} s'}  "
                  f"RTF {s['realtime_factor']:.1f}x  failures {s['failures'] or '-'}  "
                  f"({time.perf_counter() - wall0:.0f} s wall)")
        for p in pairs(summaries):
            print(f"  McNemar {p['a']} vs {p['b']}: only {p['a']} {p['only_a']}, only {p['b']} {p['only_b']}, "
                  f"p = {p['p_value']:.3g}")
        doc.append({"task": task.name, "seed": args.seed, "rows": [row(s) for s in summaries],
                    "pairs": pairs(summaries), "runs": {s["mode"]: s["runs"] for s in summaries}})
    if args.json:
        Path(args.json).write_text(json.dumps(doc, indent=1, default=str) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
