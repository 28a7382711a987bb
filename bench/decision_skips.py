"""How many of a trial's decisions a skip rule would skip: the pose and the reading within a fraction of U and U_M of
the last decided ones.

The golden plans' trials (``--seed``, trials 0..N-1, every mode) are run once with the executor's inputs recorded;
then, for each pair of fractions, a decision is counted as skipped when its measured pose is within ``fq·U`` (each
dof) and its reading within ``ff·U_M`` (each component) of the last decision taken, at most ``--run`` in a row.
Nothing is re-simulated with the rule (a skipped decision would change the rest of the run): this is the share
of decisions such a schedule could save, measured on the runs as they are.

    nice -n 5 .venv/bin/python bench/decision_skips.py [--tasks peg_hole_2d,chamfer_slot_2d] [--trials 2] [--seed 3]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

import pfplan.executor as executor_module  # noqa: E402
from models.runner import operators_for, run_one  # noqa: E402
from pfplan.cache import analyse_cached  # noqa: E402
from pfplan.plan_io import plan_resolution, read_plan  # noqa: E402
from pfplan.spec import MODES, load_task  # noqa: E402
from pfplan.trials import draw_trial  # noqa: E402

FRACTIONS = ((0.05, 0.2), (0.1, 0.3), (0.2, 0.5))


def recorded_inputs(an, ops, mode: str, draw) -> list:
    """The ``(t, q, f)`` of every decision of one trial."""
    calls = []
    decide = executor_module.Executor.decide

    def recording(self, t, q, f):
        calls.append((t, np.array(q), np.array(f)))
        return decide(self, t, q, f)

    executor_module.Executor.decide = recording
    try:
        run_one(an, ops, mode, draw)
    finally:
        executor_module.Executor.decide = decide
    return calls


def skipped(calls: list, U: np.ndarray, um: float, fq: float, ff: float, run: int) -> int:
    """Decisions within ``fq·U`` and ``ff·U_M`` of the last one taken, at most ``run`` in a row."""
    count, last, in_row = 0, None, 0
    for _, q, f in calls:
        if (last is not None and in_row < run and np.all(np.abs(q - last[0]) <= fq * U)
                and np.all(np.abs(f - last[1]) <= ff * um)):
            count, in_row = count + 1, in_row + 1
            continue
        last, in_row = (q, f), 0
    return count


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default="peg_hole_2d,chamfer_slot_2d")
    ap.add_argument("--trials", type=int, default=2)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--run", type=int, default=1, help="decisions skipped in a row at most")
    args = ap.parse_args(argv)
    print(f"{'task':16s} {'mode':10s} {'trial':>5s} {'decisions':>9s}  " +
          "  ".join(f"{fq:g} U / {ff:g} U_M" for fq, ff in FRACTIONS))
    for name in args.tasks.split(","):
        task = load_task(ROOT / "tasks" / f"{name}.yaml")
        plan = read_plan(ROOT / "tests" / "data" / "golden" / f"{name}.plan.json", task)
        an, _ = analyse_cached(task, plan_resolution(task, plan), use_cache=True)
        ops = operators_for(an, plan)
        U, um = an.cs.U, task.uncertainty.force_magnitude
        for mode in MODES:
            for i in range(args.trials):
                calls = recorded_inputs(an, ops, mode, draw_trial(task, args.seed, i))
                shares = [skipped(calls, U, um, fq, ff, args.run) / len(calls) for fq, ff in FRACTIONS]
                print(f"{name:16s} {mode:10s} {i:5d} {len(calls):9d}  " +
                      "  ".join(f"{100 * s:13.0f} %" for s in shares), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
