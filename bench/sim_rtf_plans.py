"""Real-time factor of plans executed in Drake, per task and mode, against the bare plant of the same run.

Each trial of a plan (the executor as the controller's policy, :func:`models.runner.run_one`)
is run once more with the law's output recorded (``record_desired``), and the bare plant is then the
trial's scene (its environment offset, the mode's servo gains) with no controller, no
executor, no F/T sensor and no logging: its PD servos are fed, at each plant step, the
desired state the controller gave that step (a zero-order-hold trajectory source), so it takes the very same steps (the
``exact`` column checks that the last pose equals the run's, bit for bit) at the same
contacts. Times are the simulation loop alone (scene building excluded), best of
``--repeat`` runs of each, trial by trial, run and bare interleaved: wall (``perf_counter``)
and CPU (``process_time``, which a loaded machine inflates less); the machine's load
moves both alike, so the ratio ``run/bare`` is the figure to compare (issue 11: the
executor and controllers add at most 50 %, run/bare ≤ 1.5; RTF ≥ 15× on the 2-dof tasks).

    .venv/bin/python bench/sim_rtf_plans.py [--tasks peg_hole_2d,chamfer_slot_2d] [--trials 2] [--seed 3] [--repeat 3]
        [--contact-model point]

``--contact-model point`` runs trial and bare plant with Drake's point contact instead of the scene's
hydroelastic contact (``models.scene.CONTACT_MODEL``), to see what the contact model costs; the trials'
outcomes may then differ from the shipped ones.

Plans are read from tests/data/golden/<task>.plan.json when there is one, else planned now.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


from models.runner import operators_for, run_one  # noqa: E402
from models.bare_plant import best_against_bare  # noqa: E402
from models.trial import TrialLog  # noqa: E402
from pfplan.cache import analyse_cached  # noqa: E402
from pfplan.plan_io import plan_resolution, read_plan  # noqa: E402
from pfplan.spec import MODES, load_task  # noqa: E402
from pfplan.trials import TrialDraw, draw_trial  # noqa: E402

TASKS = ("peg_hole_2d", "chamfer_slot_2d")


def desired_per_step(an, ops, mode: str, draw: TrialDraw) -> tuple[list, TrialLog]:
    """The trial run once more with the law's output recorded: the desired state (2n,) each plant
    step took, in order, and the run's log."""
    _, log = run_one(an, ops, mode, draw, record_desired=True)
    return list(log.desired), log


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default=",".join(TASKS), help="task names under tasks/, comma-separated")
    ap.add_argument("--modes", default=",".join(MODES))
    ap.add_argument("--trials", type=int, default=2)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=3, help="best of N wall times, per trial")
    ap.add_argument("--contact-model", choices=("hydroelastic_with_fallback", "point"), default=None,
                    help="override the scene's contact model (default: the scene's, hydroelastic)")
    args = ap.parse_args(argv)
    if args.contact_model is not None:
        import models.scene

        models.scene.CONTACT_MODEL = args.contact_model
    print(f"{'task':16s} {'mode':10s} {'sim s':>6s} {'run wall':>8s} {'run RTF':>7s} {'bare wall':>9s} "
          f"{'bare RTF':>8s} {'run/bare':>8s} | {'run cpu RTF':>11s} {'bare cpu RTF':>12s} {'run/bare':>8s} "
          f"{'exact':>5s}  outcomes")
    for name in args.tasks.split(","):
        task = load_task(ROOT / "tasks" / f"{name}.yaml")
        golden = ROOT / "tests" / "data" / "golden" / f"{name}.plan.json"
        plan = read_plan(golden, task) if golden.exists() else None
        an, _ = analyse_cached(task, plan_resolution(task, plan), use_cache=True)
        ops = operators_for(an, plan)
        for mode in args.modes.split(","):
            sim = run = bare = run_cpu = bare_cpu = 0.0
            outcomes, exact = [], True
            for i in range(args.trials):
                draw = draw_trial(task, args.seed, i)
                desired, log = desired_per_step(an, ops, mode, draw)
                best = best_against_bare(args.repeat, lambda: run_one(an, ops, mode, draw), an.task, mode, draw,
                                         desired)
                rec, log = best["result"], best["log"]
                exact &= best["exact"]
                sim += log.sim_time
                run += best["run_wall"]
                bare += best["bare_wall"]
                run_cpu += best["run_cpu"]
                bare_cpu += best["bare_cpu"]
                outcomes.append("ok" if rec["success"] else rec["reason"])
            print(f"{name:16s} {mode:10s} {sim:6.2f} {run:8.3f} {sim / run:7.1f} {bare:9.3f} {sim / bare:8.1f} "
                  f"{run / bare:8.2f} | {sim / run_cpu:11.1f} {sim / bare_cpu:12.1f} {run_cpu / bare_cpu:8.2f} "
                  f"{'yes' if exact else 'NO':>5s}  {','.join(outcomes)}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
