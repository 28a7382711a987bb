"""Where a 2-dof trial's time goes per plant step: the bare plant, the law, the controller's Python, the executor.

For each trial (the golden plan, ``--seed``, trials 0..N-1) four simulations of the very same steps, each timed
over the simulation loop (CPU seconds, best of ``--repeat``, interleaved):

* ``bare``: the trial's scene fed the desired state each step took (:mod:`models.bare_plant`);
* ``law``: the scene with the law, the F/T reading (bias and noise) and the log sink, its terms replayed at each
  plant step from a trajectory source (no Python runs; the last pose is checked to be the run's, bit for bit);
* ``replay``: the full trial diagram with the controller's Python at 100 Hz, the policy replaying the executor's
  commands (no executor);
* ``run``: the trial as ``pfplan simulate`` runs it (the executor deciding).

The differences, per plant step, are what each layer adds.

    nice -n 5 .venv/bin/python bench/sim_cost_split.py TASK MODE [--trials 2] [--seed 3] [--repeat 5]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from pydrake.systems.analysis import Simulator  # noqa: E402
from pydrake.systems.framework import DiagramBuilder, EventStatus  # noqa: E402
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource  # noqa: E402
from pydrake.trajectories import PiecewisePolynomial  # noqa: E402

import models.trial as trial  # noqa: E402
from controllers.base import CommandController  # noqa: E402
from controllers.law import add_law, start_memory, stop_parameters  # noqa: E402
from models.bare_plant import run_bare_plant  # noqa: E402
from models.runner import ExecutorPolicy, operators_for, push_of, run_one  # noqa: E402
from models.scene import TIME_STEP, build_scene  # noqa: E402
from pfplan.cache import analyse_cached  # noqa: E402
from pfplan.executor import Executor  # noqa: E402
from pfplan.geometry import dof_scales  # noqa: E402
from pfplan.plan_io import plan_resolution, read_plan  # noqa: E402
from pfplan.spec import load_task  # noqa: E402
from pfplan.trials import draw_trial  # noqa: E402


class Replay:
    """A policy returning recorded commands in turn."""

    def __init__(self, commands):
        self.commands, self.k = commands, 0

    def __call__(self, t, q, f):
        self.k += 1
        return self.commands[self.k - 1]


class Recording(ExecutorPolicy):
    """The executor's policy, its commands kept."""

    def __init__(self, executor, out: list):
        super().__init__(executor)
        self.out = out

    def __call__(self, t, q, f):
        cmd = super().__call__(t, q, f)
        self.out.append(cmd)
        return cmd


def run_policy(task, mode, draw, policy, **kw):
    return trial.run_trial(task, policy, mode, draw.q0, offset_W=draw.offset_W, X_WE=draw.X_WE, ft_bias=draw.ft_bias,
                           ft_noise_std=draw.ft_noise_std, rng=draw.noise_rng(), push=push_of(draw), **kw)


def terms_per_step(task, mode, draw, commands, steps: int) -> list:
    """The law's terms each plant step took, read by a simulator monitor at the end of each step (before that time's
    updates), on a run replaying ``commands``."""
    seen: dict = {}

    class Monitored(Simulator):
        def AdvanceTo(self, t):
            ctl = next(s for s in self.get_system().GetSystems() if isinstance(s, CommandController))

            def monitor(root):
                j = round(root.get_time() / TIME_STEP)
                if j * TIME_STEP == root.get_time() and j not in seen:
                    seen[j] = ctl.GetOutputPort("parameters").Eval(ctl.GetMyContextFromRoot(root)).copy()
                return EventStatus.Succeeded()

            self.set_monitor(monitor)
            return Simulator.AdvanceTo(self, t)

    trial.Simulator = Monitored
    try:
        run_policy(task, mode, draw, Replay(commands))
    finally:
        trial.Simulator = Simulator
    seen.setdefault(0, stop_parameters(np.asarray(draw.q0, float)))
    return [seen[j] for j in range(steps)]


def law_only(task, mode, draw, terms: list) -> tuple[float, np.ndarray]:
    """CPU seconds of the scene, law, reading and log sink over ``len(terms)`` steps, the terms replayed; last pose."""
    n = task.n
    scene = build_scene(task, offset_W=draw.offset_W, mode=mode, push=push_of(draw), X_WE=draw.X_WE)
    b = DiagramBuilder()
    sub = b.AddSystem(scene.diagram)
    law = add_law(b, dof_scales(task), TIME_STEP, prefix="law.")
    reading, noise = trial.add_reading(b, sub.GetOutputPort("generalized_force"), draw.ft_bias, draw.ft_noise_std, n)
    for port in law.configuration:
        b.Connect(sub.GetOutputPort("configuration"), port)
    for port in law.reading:
        b.Connect(reading.get_output_port(), port)
    times = TIME_STEP * np.arange(len(terms) + 1)
    held = PiecewisePolynomial.ZeroOrderHold(times, np.column_stack(list(terms) + [terms[-1]]))
    b.Connect(b.AddSystem(TrajectorySource(held)).get_output_port(), law.parameters)
    b.Connect(law.desired_state, sub.GetInputPort("desired_state"))
    LogVectorOutput(sub.GetOutputPort("configuration"), b, trial.LOG_PERIOD)
    sim = Simulator(b.Build())
    root = sim.get_mutable_context()
    scene.set_configuration(root, draw.q0)
    start_memory(law, root, draw.q0)
    trial.seed_noise(noise, root, draw.noise_rng())
    sim.Initialize()
    cpu0 = time.process_time()
    sim.AdvanceTo(len(terms) * TIME_STEP)
    cpu = time.process_time() - cpu0
    return cpu, sub.GetOutputPort("configuration").Eval(sub.GetMyContextFromRoot(root)).copy()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("task")
    ap.add_argument("mode")
    ap.add_argument("--trials", type=int, default=2)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    task = load_task(ROOT / "tasks" / f"{args.task}.yaml")
    plan = read_plan(ROOT / "tests" / "data" / "golden" / f"{args.task}.plan.json", task)
    an, _ = analyse_cached(task, plan_resolution(task, plan), use_cache=True)
    ops = operators_for(an, plan)
    total = dict.fromkeys(("bare", "law", "replay", "run"), 0.0)
    steps_total = 0
    for i in range(args.trials):
        draw = draw_trial(task, args.seed, i)
        commands: list = []
        log = run_policy(task, args.mode, draw, Recording(Executor(an, ops.copy(), args.mode), commands),
                         record_desired=True)
        steps, desired = log.plant_steps, list(log.desired)
        terms = terms_per_step(task, args.mode, draw, commands, steps)
        exact = np.array_equal(law_only(task, args.mode, draw, terms)[1], log.q[-1])
        best = {k: [] for k in total}
        for _ in range(args.repeat):
            best["bare"].append(run_bare_plant(task, args.mode, draw, desired)[1])
            best["law"].append(law_only(task, args.mode, draw, terms)[0])
            best["replay"].append(run_policy(task, args.mode, draw, Replay(commands)).cpu_time)
            best["run"].append(run_one(an, ops, args.mode, draw)[1].cpu_time)
        for k, v in best.items():
            total[k] += min(v)
        steps_total += steps
        print(f"trial {i}: {steps} steps, law alone ends on the run's pose: {'yes' if exact else 'NO'}; µs a step: "
              + ", ".join(f"{k} {1e6 * min(v) / steps:.0f}" for k, v in best.items()), flush=True)
    us = {k: 1e6 * v / steps_total for k, v in total.items()}
    print(f"{args.task} {args.mode}: µs a plant step: bare {us['bare']:.0f}, law+reading+noise+log "
          f"{us['law'] - us['bare']:+.0f}, controller's Python (commands replayed) {us['replay'] - us['law']:+.0f}, "
          f"executor {us['run'] - us['replay']:+.0f}; law/bare {total['law'] / total['bare']:.2f}, "
          f"replay/bare {total['replay'] / total['bare']:.2f}, run/bare {total['run'] / total['bare']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
