"""Real-time factor of 6-dof runs per control mode, against the bare plant of the same run (issue 11).

On tasks/peg_hole_6dof.yaml, trial k's draw (seed, offsets in all six dofs, F/T bias and noise,
start) and a fixed policy per mode, since the planner does not plan six dofs yet:

* damping, stiffness: straight down from the start (the chamfer takes up the lateral offset, the
  peg goes to the floor and is pressed there) for ``--duration`` simulated seconds;
* hybrid: the spiral-search baseline (:class:`models.baselines.SpiralPolicy`: guarded descent,
  spiral under a held force, insertion), until it stops or ``--duration``.

There is no executor (no PF-state classification), so the extra cost measured is the controller,
the F/T sensor and the logging. The bare plant is the same scene (the trial's environment pose,
the mode's servo gains) with no controller: its PD servos fed, each plant step, the desired state
the law gave that step (a zero-order-hold source, as in bench/sim_rtf_plans.py), so it
takes the same steps (``exact``: its last pose equals the run's bit for bit). Times are the
simulation loop, best of ``--repeat``, run and bare interleaved: wall (``perf_counter``) and CPU
(``process_time``, which a loaded machine inflates less) real-time factors.

    .venv/bin/python bench/sim_rtf_6dof.py [--trials 2] [--seed 1] [--repeat 3] [--duration 2.0] [--task PATH]

``--task`` runs another 6-dof peg file instead (the same hole built otherwise, for an A/B).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


from controllers.command import Command, constant_policy  # noqa: E402
from models.baselines import BaselineTarget, SpiralPolicy  # noqa: E402
from models.bare_plant import best_against_bare  # noqa: E402
from models.trial import run_trial  # noqa: E402
from pfplan.spec import MODES, load_task  # noqa: E402
from pfplan.trials import draw_trial, true_configuration  # noqa: E402

TASK = ROOT / "tasks" / "peg_hole_6dof.yaml"


def policy_for(target: BaselineTarget, mode: str, q0: np.ndarray):
    """The fixed policy of a mode (see the module doc); a new one per run (the spiral has state)."""
    c = target.task.control
    down = np.asarray(target.insertion, float)  # minus z
    if mode == "damping":
        return constant_policy(Command.damping(down, c.speed, c.admittance))
    if mode == "stiffness":
        return constant_policy(Command.stiffness(down, c.stiffness, c.lead))
    return SpiralPolicy(target, q0)


def run(target: BaselineTarget, mode: str, draw, duration: float, record_desired: bool = False):
    """One run of the mode's policy on the draw (``record_desired``: :func:`models.trial.run_trial`)."""
    return run_trial(target.task, policy_for(target, mode, draw.q0), mode, draw.q0, X_WE=draw.X_WE,
                     ft_bias=draw.ft_bias, ft_noise_std=draw.ft_noise_std,
                     rng=draw.noise_rng(), duration=duration, record_desired=record_desired)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modes", default=",".join(MODES))
    ap.add_argument("--trials", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=3, help="best of N wall times, per trial")
    ap.add_argument("--duration", type=float, default=2.0, help="simulated seconds at most per run")
    ap.add_argument("--task", default=str(TASK), help="the task file (default tasks/peg_hole_6dof.yaml)")
    args = ap.parse_args(argv)
    task = load_task(args.task)
    target = BaselineTarget.of(task)
    print(f"{'mode':10s} {'sim s':>6s} {'run wall':>8s} {'run RTF':>7s} {'bare wall':>9s} {'bare RTF':>8s} "
          f"{'run/bare':>8s} | {'run cpu RTF':>11s} {'bare cpu RTF':>12s} {'run/bare':>8s} {'exact':>5s}  "
          f"end (true z mm, contacts)")
    for mode in args.modes.split(","):
        sim = run_wall = bare_wall = run_cpu = bare_cpu = 0.0
        exact, ends = True, []
        for i in range(args.trials):
            draw = draw_trial(task, args.seed, i)
            log = run(target, mode, draw, args.duration, record_desired=True)
            desired = list(log.desired)
            best = best_against_bare(args.repeat, lambda: (None, run(target, mode, draw, args.duration)),
                                     task, mode, draw, desired)
            log = best["log"]
            exact &= best["exact"]
            sim += log.sim_time
            run_wall += best["run_wall"]
            bare_wall += best["bare_wall"]
            run_cpu += best["run_cpu"]
            bare_cpu += best["bare_cpu"]
            z = true_configuration(task, log.q[-1], draw.X_WE)[2]
            ends.append(f"{z * 1000:.2f} {'+'.join(log.contacts) or '-'}{' ' + log.fault if log.fault else ''}")
        print(f"{mode:10s} {sim:6.2f} {run_wall:8.3f} {sim / run_wall:7.1f} {bare_wall:9.3f} {sim / bare_wall:8.1f} "
              f"{run_wall / bare_wall:8.2f} | {sim / run_cpu:11.1f} {sim / bare_cpu:12.1f} {run_cpu / bare_cpu:8.2f} "
              f"{'yes' if exact else 'NO':>5s}  {'; '.join(ends)}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
