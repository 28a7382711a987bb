"""Real-time factor of each control mode on block_corner_2d (fixed seed).

Runs each mode from the task's start into the corner (225°, a constant command; hybrid
force-controls the normals its F/T shows) and prints sim time, wall time, real-time
factor, when both walls were first truly touched, and the final true contact set.

    .venv/bin/python bench/sim_rtf.py [--speed S] [--duration T] [--seed N]

``--speed`` overrides ``control.speed`` (admittance scaled with it, same steady force).
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np

from controllers.command import Command, constant_policy
from models.trial import run_trial
from pfplan.spec import load_task

TASK = Path(__file__).resolve().parents[1] / "tasks" / "block_corner_2d.yaml"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed", type=float, default=None)
    ap.add_argument("--duration", type=float, default=None, help="default: control.timeout")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    task = load_task(TASK)
    c = task.control
    if args.speed is not None:
        c = replace(c, speed=args.speed, admittance=c.admittance * args.speed / c.speed)
        task = replace(task, control=c)
    d = [np.cos(np.radians(225.0)), np.sin(np.radians(225.0))]

    def hybrid(t, q, f):
        basis = [b for b, fi in (([0.0, 1.0], f[1]), ([1.0, 0.0], f[0])) if fi > 0.5]
        return Command.hybrid(basis, c.force, d, c.speed)

    policies = {"damping": constant_policy(Command.damping(d, c.speed, c.admittance)),
                "stiffness": constant_policy(Command.stiffness(d, c.stiffness, c.lead)),
                "hybrid": hybrid}
    U = task.uncertainty
    print(f"block_corner_2d from {list(task.start.configuration)}, speed {c.speed} m/s, seed {args.seed}, "
          f"F/T noise {U.force_magnitude / 5:.2f} N")
    print(f"{'mode':10s} {'sim s':>6s} {'wall s':>7s} {'RTF':>6s} {'corner at s':>11s} {'peak N':>7s}  contacts")
    for mode, policy in policies.items():
        rng = np.random.default_rng(args.seed)
        log = run_trial(task, policy, mode, task.start.configuration, rng=rng,
                        ft_noise_std=U.force_magnitude / 5, duration=args.duration)
        both = np.nonzero((log.f_true[:, 0] > 0.1) & (log.f_true[:, 1] > 0.1))[0]
        corner = f"{log.t[both[0]]:.2f}" if len(both) else "-"
        print(f"{mode:10s} {log.sim_time:6.2f} {log.wall_time:7.2f} {log.real_time_factor:6.2f} {corner:>11s} "
              f"{log.peak_force:7.2f}  {','.join(log.contacts) or '-'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
