"""Trials of a six-dof plan with and without the turn guard, by trial index (issue 9; BENCHMARKS.md).

    PYTHONPATH=. nice .venv/bin/python bench/turn_guard_6dof.py tasks/peg_hole_6dof.yaml --plan P.json \
        --mode hybrid --trials 0-4 --seed 1 [--no-guard] [--json R.json]

Trial ``k`` is ``pfplan simulate``'s trial ``k`` of the same seed (``draw_trial(task, seed, k)``, the same
analysis and operators), so a list of indices re-runs chosen trials of a campaign. Prints one line a trial
(success, reason, time, the guard's range and how many commands it changed) and the summary; ``--json``
writes the results document of ``pfplan simulate --json`` (its ``runs`` carry ``guarded``: commands the guard
changed). Deterministic: every draw comes from ``--seed``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time


def _indices(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b) + 1)) if b else [int(a)]
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("task")
    p.add_argument("--plan", required=True)
    p.add_argument("--mode", default="damping", choices=("damping", "stiffness", "hybrid"))
    p.add_argument("--trials", type=_indices, default=[0], help="indices: 0-19 or 1,3,7")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--no-guard", action="store_true", help="the turn guard off (pfplan.turn_guard.TURN_GUARD)")
    p.add_argument("--json")
    p.add_argument("--trace", metavar="DIR", help="write each trial's log (t, q, readings, states, directions) "
                   "as DIR/<mode>-<k>.npz")
    args = p.parse_args(argv)

    import pfplan.turn_guard as turn_guard
    from models.runner import operators_for, run_one
    from pfplan.cache import analyse_cached
    from pfplan.plan_io import plan_resolution, read_plan
    from pfplan.spec import load_task
    from pfplan.trials import draw_trial, summarise

    turn_guard.TURN_GUARD = not args.no_guard
    task = load_task(args.task)
    plan = read_plan(args.plan, task)
    an, _ = analyse_cached(task, plan_resolution(task, plan))
    ops = operators_for(an, plan, args.plan)
    t0 = time.process_time()
    rng = turn_guard.goal_turn_range(an)
    print(f"guard {'on' if turn_guard.TURN_GUARD else 'off'}; range "
          f"{None if rng is None else [list(map(float, rng[1])), list(map(float, rng[2]))]} "
          f"({time.process_time() - t0:.1f} s CPU)", flush=True)
    guarded = {"n": 0}
    original = turn_guard.TurnGuard.command

    def counting(self, name, d, q_hat):
        out = original(self, name, d, q_hat)
        guarded["n"] += out is not None
        return out

    turn_guard.TurnGuard.command = counting
    records = []
    for k in args.trials:
        guarded["n"] = 0
        rec, log = run_one(an, ops, args.mode, draw_trial(task, args.seed, k))
        rec["guarded"] = guarded["n"]
        rec["last_pose"] = log.q[-1].tolist() if len(log.q) else None
        if args.trace:
            import numpy as np

            np.savez(f"{args.trace}/{args.mode}-{k}.npz", t=log.t, q=log.q, f=log.f_meas, f_true=log.f_true,
                     d=log.directions, states=np.array([s or "" for s in log.states]))
        records.append(rec)
        print(f"trial {k}: {'ok' if rec['success'] else rec['reason']} t={rec['time']:.2f} s "
              f"wall={rec['wall_time']:.0f} s guarded={rec['guarded']} replans={rec['replans']} "
              f"escapes={rec['loop_escapes']} {rec.get('fault', '')}", flush=True)
    doc = summarise(task, args.mode, args.seed, records)
    print(json.dumps({k: v for k, v in doc.items() if k != "runs"}, indent=1))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(doc, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
