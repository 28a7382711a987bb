"""Tasks with a rotational dof (issue 8): plan time and size, then trials per mode in Drake.

    .venv/bin/python bench/rotation.py [--tasks peg_hole_3dof peg_hole_ry] [--trials 30] [--seed 1]
        [--first 0] [--analyses DIR]

Per task: the stage times (wall), the CPU time of the whole plan (this process; less
sensitive to a shared machine's load than the wall times), peak memory (max RSS of this process), FCL queries, C-surfaces,
formations, PF-states, CGraph edges, SOLGraph states; then per mode the success count over
``--trials`` trials (draws ``pfplan.trials.draw_trial(task, seed, i)``: offsets in every dof,
the turn included), the failure reasons and the mean time to the goal. Like ``pfplan plan``, it
plans with one OpenBLAS thread unless ``OPENBLAS_NUM_THREADS`` is set (set before numpy loads).
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time
from collections import Counter
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as pfplan.cli sets it for ``pfplan plan``

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from models.runner import run_one  # noqa: E402
from pfplan.cache import pickle_without_scene, unpickle_with_scene  # noqa: E402
from pfplan.run_operators import Operators  # noqa: E402
from pfplan.pipeline import analyse, solve  # noqa: E402
from pfplan.spec import load_task  # noqa: E402
from pfplan.trials import draw_trial  # noqa: E402

MODES = ("damping", "stiffness", "hybrid")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", nargs="+", default=["peg_hole_3dof", "peg_hole_ry"])
    ap.add_argument("--trials", type=int, default=30)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--modes", nargs="+", default=list(MODES))
    ap.add_argument("--first", type=int, default=0, help="index of the first trial (default 0)")
    ap.add_argument("--analyses", type=Path, default=None,
                    help="folder of pickled analyses <task>.an.pkl: read when present (the plan is made "
                         "anew), else analysed and written there; the stage times are then those of the "
                         "run that wrote them")
    args = ap.parse_args()
    for name in args.tasks:
        task = load_task(ROOT / "tasks" / f"{name}.yaml")
        t0, c0 = time.perf_counter(), time.process_time()
        stored = args.analyses / f"{name}.an.pkl" if args.analyses else None
        if stored is not None and stored.exists():
            an = unpickle_with_scene(stored.read_bytes(), task)
        else:
            an = analyse(task)
            if stored is not None:
                stored.parent.mkdir(parents=True, exist_ok=True)
                stored.write_bytes(pickle_without_scene(an, task))
        sol = solve(an)
        total, cpu = time.perf_counter() - t0, time.process_time() - c0
        formations = sum(1 for h in an.cs.hypotheses if len(h.surfaces) > 1)
        stages = ", ".join(f"{k} {v:.1f} s" for k, v in an.timings.items())
        print(f"## {name}: plan {total:.1f} s wall, {cpu:.1f} s CPU ({stages}); peak RSS "
              f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB; {an.cs.fcl_queries:,} FCL queries")
        print(f"   {len(an.cs.surfaces)} C-surfaces, {formations} formations, {len(an.partition.states)} PF-states, "
              f"{an.cgraph.number_of_edges()} CGraph edges, SOLGraph {len(sol.states)} states", flush=True)
        ops = Operators.from_solution(an, sol)
        print("| mode | success | failures | time to goal mean (s) | replans | failed trials |")
        print("|---|---|---|---|---|---|")
        for mode in args.modes:
            recs = [run_one(an, ops, mode, draw_trial(task, args.seed, i))[0]
                    for i in range(args.first, args.first + args.trials)]
            ok = [r for r in recs if r["success"]]
            fails = Counter(r["reason"] for r in recs if not r["success"])
            mean = sum(r["time"] for r in ok) / len(ok) if ok else float("nan")
            failed = [r["trial"] for r in recs if not r["success"]]
            print(f"| {mode} | {len(ok)}/{len(recs)} | {', '.join(f'{k} {v}' for k, v in fails.items()) or '-'} | "
                  f"{mean:.2f} | {sum(r['replans'] for r in recs)} | {failed} |", flush=True)


if __name__ == "__main__":
    main()
