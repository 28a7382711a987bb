"""Trials of one generated rotating family member, one line per trial as it ends (paired draws).

    PYTHONPATH=. .venv/bin/python bench/member_trials.py peg-rz-002 --trials 0-9 --modes damping hybrid \
        --json /tmp/rz002.json

The member is ``pfplan.rotating_families.rotating_family(seed, rz, ry)``'s (as ``bench/rotating_families.py``
plans it: ``analyse`` + ``solve``); trial k of every mode is ``pfplan.trials.draw_trial(task, seed, k)``, run by
``models.runner.run_one`` with one set of operators and its memo of run-time plans for all, as
``bench/families.py`` does. Printed per trial: mode, index, outcome, loop escapes, replans, simulated time,
wall time and the last states; then the successes per mode. ``--json`` writes every record (the states and
the run's outcome: a paired comparison of two branches compares them).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def _indices(text: str) -> list[int]:
    out = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("name", help="a member, e.g. peg-rz-002")
    ap.add_argument("--rz", type=int, default=8)
    ap.add_argument("--ry", type=int, default=4)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--trials", default="0-9", help="trial indices, e.g. 0-9 or 0,3,5-7 (default 0-9)")
    ap.add_argument("--modes", nargs="+", default=["damping", "hybrid"])
    ap.add_argument("--json", help="write the records here")
    args = ap.parse_args(argv)

    from models.runner import run_one
    from pfplan.pipeline import analyse, solve
    from pfplan.rotating_families import rotating_family
    from pfplan.run_operators import Operators
    from pfplan.spec import task_from_dict
    from pfplan.trials import draw_trial

    doc = {d["name"]: d for d in rotating_family(args.seed, args.rz, args.ry)}[args.name]
    c0 = time.process_time()
    an = analyse(task_from_dict(doc))
    sol = solve(an)
    print(f"{args.name}: planned in {time.process_time() - c0:.1f} s CPU, SOLGraph {len(sol.states)}", flush=True)
    ops = Operators.from_solution(an, sol)
    out = {}
    for mode in args.modes:
        recs = out[mode] = []
        for i in _indices(args.trials):
            rec, _ = run_one(an, ops, mode, draw_trial(an.task, args.seed, i))
            recs.append(rec)
            print(f"{mode} {i}: {'success' if rec['success'] else rec['reason']}, escapes {rec['loop_escapes']}, "
                  f"replans {rec['replans']}, sim {rec['sim_time']:.2f} s, wall {rec['wall_time']:.0f} s, "
                  f"last {rec['states'][-4:]}", flush=True)
        print(f"{mode}: {sum(r['success'] for r in recs)}/{len(recs)}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps({"name": args.name, "seed": args.seed, "modes": out}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
