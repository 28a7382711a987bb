"""Real-time factor of plans executed in Drake, per task and mode, against the bare plant of the same run.

Each trial of a plan (the executor as the controller's policy, :func:`models.runner.run_one`)
is followed by the bare plant on the same scene (the trial's environment offset, the mode's
servo gains) with no controller and no executor: the desired state of the PD servos replayed
from the trial's log (``[q, 0]``, a piecewise-constant input changed every log period), so it
meets about the same contacts for the same simulated time. Wall times are the simulation loop
alone (scene building excluded), best of ``--repeat`` runs of each, trial by trial; the
machine's load moves both alike, so the ratio ``run/bare`` is the figure to compare (issue 11:
the executor and controllers add at most 50 %, run/bare ≤ 1.5; RTF ≥ 15× on the 2-dof tasks).

    .venv/bin/python bench/sim_rtf_plans.py [--tasks peg_hole_2d,chamfer_slot_2d] [--trials 2] [--seed 3] [--repeat 3]

Plans are read from tests/data/golden/<task>.plan.json when there is one, else planned now.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pydrake.systems.analysis import Simulator  # noqa: E402

from models.runner import operators_for, run_one  # noqa: E402
from models.scene import build_scene  # noqa: E402
from models.trial import LOG_PERIOD, TrialLog  # noqa: E402
from pfplan.cache import analyse_cached  # noqa: E402
from pfplan.plan_io import plan_resolution, read_plan  # noqa: E402
from pfplan.spec import MODES, load_task  # noqa: E402
from pfplan.trials import TrialDraw, draw_trial  # noqa: E402

TASKS = ("peg_hole_2d", "chamfer_slot_2d")


def bare_plant(an, mode: str, draw: TrialDraw, log: TrialLog) -> float:
    """Wall seconds of the trial's scene alone, its servos fed the run's logged poses as setpoints."""
    task = an.task
    scene = build_scene(task, offset_W=draw.offset_W, X_WE=draw.X_WE, mode=mode)
    ctx = scene.diagram.CreateDefaultContext()
    scene.set_configuration(ctx, draw.q0)
    port = scene.diagram.GetInputPort("desired_state")
    n = task.n
    zeros = np.zeros(n)
    port.FixValue(ctx, np.concatenate([draw.q0, zeros]))
    sim = Simulator(scene.diagram, ctx)
    sim.Initialize()
    wall0 = time.perf_counter()
    for k in range(1, int(round(log.sim_time / LOG_PERIOD)) + 1):
        port.FixValue(ctx, np.concatenate([log.q[min(k - 1, len(log.q) - 1)], zeros]))
        sim.AdvanceTo(k * LOG_PERIOD)
    return time.perf_counter() - wall0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default=",".join(TASKS), help="task names under tasks/, comma-separated")
    ap.add_argument("--modes", default=",".join(MODES))
    ap.add_argument("--trials", type=int, default=2)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=3, help="best of N wall times, per trial")
    args = ap.parse_args(argv)
    print(f"{'task':16s} {'mode':10s} {'sim s':>6s} {'run wall':>8s} {'run RTF':>7s} {'bare wall':>9s} "
          f"{'bare RTF':>8s} {'run/bare':>8s}  outcomes")
    for name in args.tasks.split(","):
        task = load_task(ROOT / "tasks" / f"{name}.yaml")
        golden = ROOT / "tests" / "data" / "golden" / f"{name}.plan.json"
        plan = read_plan(golden, task) if golden.exists() else None
        an, _ = analyse_cached(task, plan_resolution(task, plan), use_cache=True)
        ops = operators_for(an, plan)
        for mode in args.modes.split(","):
            sim = run = bare = 0.0
            outcomes = []
            for i in range(args.trials):
                draw = draw_trial(task, args.seed, i)
                walls, bares = [], []
                for _ in range(args.repeat):
                    rec, log = run_one(an, ops, mode, draw)
                    walls.append(log.wall_time)
                    bares.append(bare_plant(an, mode, draw, log))
                sim += log.sim_time
                run += min(walls)
                bare += min(bares)
                outcomes.append("ok" if rec["success"] else rec["reason"])
            print(f"{name:16s} {mode:10s} {sim:6.2f} {run:8.3f} {sim / run:7.1f} {bare:9.3f} {sim / bare:8.1f} "
                  f"{run / bare:8.2f}  {','.join(outcomes)}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
