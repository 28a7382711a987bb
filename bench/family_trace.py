"""One trial of a generated family member with the executor's decisions: each change of the reading's state,
the state held or the command, with the measured pose, the pose relative to the true environment, the reading.

    PYTHONPATH=. .venv/bin/python bench/family_trace.py slot-001 --mode damping --trial 1 --seed 2
    PYTHONPATH=. .venv/bin/python bench/family_trace.py peg-ry-001 --mode damping --trial 3 --seed 3

The member is ``pfplan.families.family(seed, slots, corners)``'s, or for a name ``peg-rz-*``/``peg-ry-*``
``pfplan.rotating_families.rotating_family(seed, rz, ry)``'s, planned as ``bench/families.py`` and
``bench/rotating_families.py`` plan it (``analyse`` + ``solve``); the trial is ``pfplan.trials.draw_trial(task, seed, trial)``, run as
``models.runner.run_one`` runs it. Columns: simulated time (s); measured pose and the pose relative to the
environment's true pose (mm, and mrad for a turn: :func:`pfplan.trials.true_configuration`); the F/T reading (N); the state the reading classifies in
(:func:`pfplan.identification.classify_reading`), the state held after the decision, the commanded direction
(deg in the plane of two translations; else the direction's components) and the loop escapes so far. Lines that differ from the one before in none of the last four are left out.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("name", help="the member, e.g. slot-001")
    ap.add_argument("--mode", default="damping")
    ap.add_argument("--trial", type=int, default=0)
    ap.add_argument("--seed", type=int, default=2, help="family and trial seed (default 2)")
    ap.add_argument("--slots", type=int, default=26)
    ap.add_argument("--corners", type=int, default=6)
    ap.add_argument("--all", action="store_true", help="print every decision, not only the changes")
    ap.add_argument("--rz", type=int, default=8, help="x-y-rz members of a rotating family (default 8)")
    ap.add_argument("--ry", type=int, default=4, help="x-z-ry members of a rotating family (default 4)")
    args = ap.parse_args(argv)

    from models.runner import ExecutorPolicy, judge, push_of
    from models.trial import run_trial
    from pfplan.executor import Executor
    from pfplan.families import family
    from pfplan.identification import classify_reading
    from pfplan.pipeline import analyse, solve
    from pfplan.run_operators import Operators
    from pfplan.spec import task_from_dict
    from pfplan.rotating_families import rotating_family
    from pfplan.trials import draw_trial, true_configuration

    members = (rotating_family(args.seed, args.rz, args.ry) if args.name.startswith("peg-r")
               else family(args.seed, args.slots, args.corners))
    doc = {d["name"]: d for d in members}[args.name]
    an = analyse(task_from_dict(doc))
    ops = Operators.from_solution(an, solve(an))
    draw = draw_trial(an.task, args.seed, args.trial)
    rows = []

    class Logged(Executor):
        def decide(self, t, q_hat, f_hat):
            s = classify_reading(self.an, q_hat, f_hat)
            d = super().decide(t, q_hat, f_hat)
            if d.direction is None:
                cmd = None
            elif len(d.direction) == 2:
                cmd = round(float(np.degrees(np.arctan2(d.direction[1], d.direction[0]))), 1)
            else:
                cmd = np.round(d.direction, 2).tolist()
            rows.append((t, np.array(q_hat), np.array(f_hat), s.name if s is not None else None, d.state, cmd,
                         len(self.escapes), d.outcome))
            return d

    ex = Logged(an, ops.copy(), args.mode)
    log = run_trial(an.task, ExecutorPolicy(ex), args.mode, draw.q0, offset_W=draw.offset_W, X_WE=draw.X_WE,
                    ft_bias=draw.ft_bias, ft_noise_std=draw.ft_noise_std, rng=draw.noise_rng(),
                    state_names=an.partition.names, push=push_of(draw))
    ok, reason = judge(an.task, log, ex.outcome) if log.fault is None else (False, log.fault)
    print(f"{args.name} {args.mode} trial {args.trial} (seed {args.seed}): {'success' if ok else reason}; offset "
          f"{np.round(draw.offset * 1e3, 2).tolist()} (mm, mrad); true contacts at the end {log.contacts}")
    last = None
    for t, q, f, name, held, cmd, esc, out in rows:
        key = (name, held, cmd, esc, out)
        if key == last and not args.all:
            continue
        last = key
        rel = true_configuration(an.task, q, draw.X_WE) * 1e3 if draw.X_WE is not None else (q - draw.offset[:len(q)]) * 1e3
        print(f"{t:6.3f}  q {np.round(q * 1e3, 2).tolist()}  rel {np.round(rel, 2).tolist()}  f {np.round(f, 2).tolist()}"
              f"  reads {name}  holds {held}  cmd {cmd}  escapes {esc}" + (f"  -> {out.value}" if out else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
