"""Real-time factor of a rotating run per control mode, against the bare plant of the same run.

On the rotation fixtures (tests/data/rotation: x-y-rz and x-z-ry, the 8 mm rectangular peg by
its slot) each mode runs the hand-made sequence of tests/test_rotation_execution.py: a peg
tilted by 0.1 rad comes straight down onto a block's top, then slides towards the slot and
tips in (damping, stiffness) or turns flat while holding the force (hybrid). The bare plant
is the same scene without a controller: the desired state of the PD servos replayed from the
run's log (a piecewise-constant input, changed every log period), so it meets the same
contacts. Prints sim s, wall s and the real-time factor of both, and their ratio.

    .venv/bin/python bench/sim_rtf_rotation.py [--duration T] [--repeat N]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from controllers.command import Command
from models.scene import build_scene
from models.trial import LOG_PERIOD, run_trial
from pfplan.spec import load_task

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "rotation"
WIDTH = 0.007964
SIDE = {"rz": 1.0, "ry": -1.0}
DOWN = np.array([0.0, -1.0, 0.0])


def sequence(which: str, task, mode: str):
    """The policy, the start of the run (see the module doc) and the list in which the policy
    notes the time of the first contact (tests/test_rotation_execution.py runs it too)."""
    c = task.control
    touched = []
    slide = np.array([-0.6 * SIDE[which], -0.8, 0.0])

    def policy(t, q, f):
        if not touched and np.linalg.norm(f) > 1.0:
            touched.append(t)
        if mode == "hybrid":
            if not touched:
                return Command.hybrid([], c.force, DOWN, c.speed)
            return Command.hybrid([[0.0, 1.0, 0.0]], c.force, [0, 0, -1] if q[2] > 0.003 else DOWN, 0.1 * c.speed)
        d = slide if touched else DOWN
        if mode == "damping":
            return Command.damping(d, c.speed, c.admittance)
        return Command.stiffness(d, c.stiffness, c.lead)

    theta = 0.1
    q0 = np.array([0.009 * SIDE[which], 0.001 + WIDTH / 2 * np.sin(theta), theta])
    return policy, q0, touched


def bare_plant(task, mode: str, q0: np.ndarray, q_log: np.ndarray, duration: float) -> float:
    """Wall seconds of the scene alone, its servos fed the run's logged poses as setpoints."""
    scene = build_scene(task, mode=mode)
    ctx = scene.diagram.CreateDefaultContext()
    scene.set_configuration(ctx, q0)
    port = scene.diagram.GetInputPort("desired_state")
    n = task.n
    port.FixValue(ctx, np.concatenate([q0, np.zeros(n)]))
    sim = Simulator(scene.diagram, ctx)
    sim.Initialize()
    wall0 = time.perf_counter()
    for k in range(1, int(round(duration / LOG_PERIOD)) + 1):
        q_d = q_log[min(k - 1, len(q_log) - 1)]
        port.FixValue(ctx, np.concatenate([q_d, np.zeros(n)]))
        sim.AdvanceTo(k * LOG_PERIOD)
    return time.perf_counter() - wall0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--repeat", type=int, default=3, help="best of N wall times")
    args = ap.parse_args(argv)
    print(f"{'task':8s} {'mode':10s} {'sim s':>6s} {'run wall':>8s} {'run RTF':>7s} {'bare wall':>9s} "
          f"{'bare RTF':>8s} {'run/bare':>8s}  turn range  contacts")
    for which in ("rz", "ry"):
        task = load_task(DATA / f"peg_slot_{which}.yaml")
        for mode in ("damping", "stiffness", "hybrid"):
            walls, bares = [], []
            for _ in range(args.repeat):
                policy, q0, _ = sequence(which, task, mode)
                log = run_trial(task, policy, mode, q0, duration=args.duration)
                walls.append(log.wall_time)
                bares.append(bare_plant(task, mode, q0, log.q, log.sim_time))
            run, bare = min(walls), min(bares)
            print(f"{which:8s} {mode:10s} {log.sim_time:6.2f} {run:8.3f} {log.sim_time / run:7.1f} {bare:9.3f} "
                  f"{log.sim_time / bare:8.1f} {run / bare:8.2f}  {np.ptp(log.q[:, 2]):.3f} rad  "
                  f"{','.join(log.contacts) or '-'}{'  ' + log.fault if log.fault else ''}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
