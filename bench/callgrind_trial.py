"""Instructions of one trial's simulation, against its bare plant: a load-independent measure for callgrind.

The script plans nothing: it loads the golden plan's analysis, runs the trials once to warm the process (and to
record the bare plant's desired states), then, when ``--flag F`` is given, writes ``F.ready`` (its pid) and waits
for ``F.go`` before running the measured trials: so valgrind can run uninstrumented through the imports and the
set-up and count only the simulations.

    valgrind --tool=callgrind --instr-atstart=no --collect-atstart=no \\
        --toggle-collect='drake::systems::Simulator<double>::AdvanceTo*' --callgrind-out-file=OUT \\
        .venv/bin/python bench/callgrind_trial.py TASK MODE run|bare [--trials 1] [--seed 3] --flag /tmp/F &
    # once /tmp/F.ready exists:  callgrind_control -i on $(cat /tmp/F.ready); touch /tmp/F.go
    grep '^summary:' OUT

Only ``Simulator::AdvanceTo`` is counted: the simulation loop, with the controller's Python decisions (called from
its periodic event inside it), not the scene's building or the log's processing.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from models.bare_plant import run_bare_plant  # noqa: E402
from models.runner import operators_for, run_one  # noqa: E402
from pfplan.cache import analyse_cached  # noqa: E402
from pfplan.plan_io import plan_resolution, read_plan  # noqa: E402
from pfplan.spec import load_task  # noqa: E402
from pfplan.trials import draw_trial  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("task")
    ap.add_argument("mode")
    ap.add_argument("what", choices=("run", "bare"))
    ap.add_argument("--trials", type=int, default=1)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--flag", default=None, help="write FLAG.ready and wait for FLAG.go before the measured trials")
    args = ap.parse_args(argv)
    task = load_task(ROOT / "tasks" / f"{args.task}.yaml")
    plan = read_plan(ROOT / "tests" / "data" / "golden" / f"{args.task}.plan.json", task)
    an, _ = analyse_cached(task, plan_resolution(task, plan), use_cache=True)
    ops = operators_for(an, plan)
    draws = [draw_trial(task, args.seed, i) for i in range(args.trials)]
    desired = [list(run_one(an, ops, args.mode, d, record_desired=True)[1].desired) for d in draws]

    def trials():
        for draw, steps in zip(draws, desired):
            if args.what == "run":
                run_one(an, ops, args.mode, draw)
            else:
                run_bare_plant(task, args.mode, draw, steps)

    trials()  # warm
    if args.flag:
        Path(args.flag + ".ready").write_text(str(os.getpid()))
        while not Path(args.flag + ".go").exists():
            time.sleep(0.05)
    trials()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
