"""Wall and CPU time per trial of the executor on a 6-dof plan, with the decisions' share (issue 9, issue 11 item 7).

Runs trials ``0 .. --trials-1`` of ``--seed`` (the draws of ``pfplan simulate``) of a plan in one process, in
order, as :func:`models.campaign.run_campaign` runs them (the run-time memos, the re-plans and the slices
built at run time carry over from one trial to the next, as in a campaign), and prints per trial: the
simulated seconds, the wall (``perf_counter``) and CPU (``process_time``) seconds of the trial, their
real-time factors, the CPU seconds spent in the executor's decisions (:meth:`pfplan.executor.Executor.decide`)
and, of those, in its re-plans (:meth:`pfplan.run_operators.ReplanMemo.operators`, a plan from a state met at
run time or a loop's escape; kept for the later trials).
``--json`` writes the results document of ``pfplan simulate --json`` (the same records; compare two of
them with ``wall_time`` left out to check that two builds decide alike) with the timings added as
``timing``. ``--bare`` also runs, after each trial, its bare plant (:func:`models.bare_plant.run_bare_plant`:
the trial's scene alone, its servos fed the desired state the trial's law gave at each plant step, no Python
during the simulation) and prints its CPU seconds and real-time factor beside the trial's: the plant's own
cost on the very trials the executor decided (recording the desired states is the only change to the trial).

    PYTHONPATH=. .venv/bin/python bench/executor_6dof.py tasks/peg_hole_6dof.yaml --plan P --mode damping \\
        --trials 3 [--seed 1] [--json OUT]

With ``PYTHONPATH`` set to another checkout, that checkout's ``pfplan``, ``models`` and ``controllers`` are
timed (the A/B of BENCHMARKS.md).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

try:
    import pfplan  # noqa: F401  (the checkout on PYTHONPATH, when one is given)
except ImportError:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main(argv=None) -> int:
    from models.runner import operators_for, run_one
    from pfplan.cache import analyse_cached
    from pfplan.executor import Executor
    from pfplan.plan_io import plan_resolution, read_plan
    from pfplan.run_operators import ReplanMemo
    from pfplan.spec import load_task
    from pfplan.trials import draw_trial, summarise

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("task")
    ap.add_argument("--plan", required=True)
    ap.add_argument("--mode", default="damping")
    ap.add_argument("--trials", type=int, default=3)
    ap.add_argument("--first", type=int, default=0, help="the first trial's index")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", default=None)
    ap.add_argument("--store", action="store_true",
                    help="read the run-time plans and slices of earlier campaigns before the trials and write them "
                         "after (pfplan.run_store; main has none: leave it off there)")
    ap.add_argument("--bare", action="store_true",
                    help="after each trial, run its bare plant fed the trial's desired states (models.bare_plant)")
    args = ap.parse_args(argv)
    task = load_task(args.task)
    plan = read_plan(args.plan, task)
    an, _ = analyse_cached(task, plan_resolution(task, plan))
    ops = operators_for(an, plan, args.plan)
    if args.store:
        from pfplan import run_store

        c0 = time.process_time()
        store, note = run_store.Campaign.open(an, ops, plan_resolution(task, plan))
        print(f"store {note.status}: {note.replans} re-plans, {note.slices} slices, {time.process_time() - c0:.1f} s CPU "
              f"({store.path})", flush=True)

    decide_cpu = [0.0]
    original = Executor.decide

    def timed(self, t, q_hat, f_hat):
        c0 = time.process_time()
        try:
            return original(self, t, q_hat, f_hat)
        finally:
            decide_cpu[0] += time.process_time() - c0

    Executor.decide = timed
    replan_cpu = [0.0]
    replan = ReplanMemo.operators

    def timed_replan(self, *a, **k):
        c0 = time.process_time()
        try:
            return replan(self, *a, **k)
        finally:
            replan_cpu[0] += time.process_time() - c0

    ReplanMemo.operators = timed_replan
    print(f"{'trial':>5s} {'ok':>3s} {'sim s':>6s} {'wall s':>8s} {'cpu s':>8s} {'RTF wall':>8s} {'RTF cpu':>8s} "
          f"{'decide cpu s':>12s} {'replan cpu s':>12s} {'states':>6s}" + (f" {'bare cpu s':>10s} {'bare RTF':>8s}"
                                                                          if args.bare else ""), flush=True)
    records, timing = [], []
    for i in range(args.first, args.first + args.trials):
        decide_cpu[0] = replan_cpu[0] = 0.0
        w0, c0 = time.perf_counter(), time.process_time()
        draw = draw_trial(task, args.seed, i)
        rec, log = run_one(an, ops, args.mode, draw, record_desired=args.bare)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        records.append(rec)
        sim = rec["sim_time"]
        timing.append({"trial": i, "sim": sim, "wall": wall, "cpu": cpu, "decide_cpu": decide_cpu[0],
                       "replan_cpu": replan_cpu[0]})
        bare = ""
        if args.bare and log.desired is not None and len(log.desired):
            from models.bare_plant import run_bare_plant

            _, bare_cpu, _ = run_bare_plant(task, args.mode, draw, list(log.desired))
            timing[-1]["bare_cpu"] = bare_cpu
            bare = f" {bare_cpu:10.2f} {sim / bare_cpu:8.2f}"
        print(f"{i:5d} {'yes' if rec['success'] else 'no':>3s} {sim:6.2f} {wall:8.1f} {cpu:8.1f} {sim / wall:8.3f} "
              f"{sim / cpu:8.3f} {decide_cpu[0]:12.1f} {replan_cpu[0]:12.1f} {len(rec['states']):6d}{bare}", flush=True)
    sim = sum(t["sim"] for t in timing)
    wall = sum(t["wall"] for t in timing)
    cpu = sum(t["cpu"] for t in timing)
    dec = sum(t["decide_cpu"] for t in timing)
    rep = sum(t["replan_cpu"] for t in timing)
    bare = ""
    if args.bare and all("bare_cpu" in t for t in timing):
        b = sum(t["bare_cpu"] for t in timing)
        bare = f" {'':6s} {b:10.2f} {sim / b:8.2f}"
    print(f"{'all':>5s} {sum(r['success'] for r in records):3d} {sim:6.2f} {wall:8.1f} {cpu:8.1f} {sim / wall:8.3f} "
          f"{sim / cpu:8.3f} {dec:12.1f} {rep:12.1f}{bare}", flush=True)
    if args.store:
        c0 = time.process_time()
        note = store.close()
        print(f"store {note.status}: {note.replans} re-plans, {note.slices} slices, {time.process_time() - c0:.1f} s CPU",
              flush=True)
    if args.json:
        doc = summarise(task, args.mode, args.seed, records)
        doc["timing"] = timing
        Path(args.json).write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
