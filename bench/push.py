"""Recovery from a push: the shipped plans under a force pulse on the part (issue 12, item 8).

Plain script, fixed seed:

    .venv/bin/python bench/push.py [--trials 100] [--push 20] [--seed 1] [--tasks ...] [--json out.json]

Each trial is ``pfplan simulate --push N``: the usual draws (offset, F/T bias and noise,
start) plus a pulse of N newtons for ``PUSH_DURATION`` s on the part, at a time uniform in
``PUSH_WINDOW`` and a direction uniform in the task's translational dofs
(:func:`pfplan.trials.draw_trial`). A pulse that would begin after the trial ended never
happens; the recovery rate counts only the trials whose pulse began ("pushed"), and the
success rate counts all trials. Prints one table per task and the recovery per mode.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from models.campaign import run_campaign  # noqa: E402
from models.runner import operators_for  # noqa: E402
from pfplan.report import results_table  # noqa: E402
from pfplan.cache import analyse_cached  # noqa: E402
from pfplan.spec import MODES, load_task  # noqa: E402
from pfplan.trials import PUSH_DURATION, PUSH_WINDOW  # noqa: E402

TASKS = ["tasks/block_corner_2d.yaml", "tasks/peg_hole_2d.yaml"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=100, help="trials per mode and task")
    ap.add_argument("--push", type=float, default=20.0, help="pulse size (N)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--offset-scale", type=float, default=1.0,
                    help="draw the environment offset in +-K*U (K > 1: beyond the declared uncertainty)")
    ap.add_argument("--modes", default=",".join(MODES))
    ap.add_argument("--tasks", default=",".join(TASKS))
    ap.add_argument("--json", help="write every mode's results document (failed runs kept) here")
    args = ap.parse_args()
    print(f"push {args.push:g} N for {PUSH_DURATION} s, starting uniformly in {PUSH_WINDOW} s; offsets in "
          f"+-{args.offset_scale:g} U; seed {args.seed}")
    out = []
    for task_path in args.tasks.split(","):
        an, _ = analyse_cached(load_task(ROOT / task_path))
        ops = operators_for(an, None)
        results = []
        for mode in args.modes.split(","):
            t0 = time.perf_counter()
            r = run_campaign(an, ops, mode, args.trials, args.seed, push=args.push, quiet=True,
                             offset_scale=args.offset_scale)
            r["wall_seconds"] = time.perf_counter() - t0
            runs = r.pop("runs")
            r["failed_runs"] = [x for x in runs if not x["success"]]
            results.append(r)
        print(f"\n{an.task.name}: {args.trials} trials per mode")
        print(results_table(results))
        for r in results:
            if "pushed" not in r:  # --push 0: the control run
                print(f"  {r['mode']:<9} no push, all trials {r['successes']}/{r['trials']}, wall "
                      f"{r['wall_seconds']:.0f} s", flush=True)
                continue
            rate = r["recovered"] / r["pushed"] if r["pushed"] else float("nan")
            print(f"  {r['mode']:<9} pushed {r['pushed']:>3}, recovered {r['recovered']:>3} ({100 * rate:.1f}%), "
                  f"all trials {r['successes']}/{r['trials']}, replans {r['replans']}, wall {r['wall_seconds']:.0f} s",
                  flush=True)
        out.extend(results)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
