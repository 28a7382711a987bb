"""Tasks a new user writes (branch user12): plan each task of bench/user12_tasks/ through the
command line as a user would, then `pfplan compare --plan` it (paired trials, fixed seed).

Plain script, fixed seed:

    .venv/bin/python bench/user12_tasks.py [--trials 20] [--seed 1] [--tasks name=trials,...]
                                           [--modes damping,stiffness,hybrid,position] [--out DIR]

Each task is planned with `pfplan plan --no-cache` (at the resolution in RESOLUTION when the
task's own grid loses its goal, as the error message says), then compared with `--jobs 1`
(one process: the machine is shared). Prints one markdown row per task and mode and writes
the compare documents to DIR/<task>.compare.json.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TASKS = ROOT / "bench" / "user12_tasks"
#: the resolution `pfplan plan` names when the task's own grid loses the goal surface
RESOLUTION = {"stepped_slot_2d": "0.125", "vblock_mesh_2d": "0.125"}
ORDER = ["asym_chamfer_2d", "stepped_slot_2d", "vblock_mesh_2d", "odd_corner_3d", "odd_corner_3d_widened",
         "tilt_ry", "wide_chamfer_rz"]


def _cli(*argv: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "pfplan.cli", *argv], capture_output=True, text=True, env=env)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--tasks", default="", help="name=trials,... (default: every task at --trials)")
    ap.add_argument("--modes", default="damping,stiffness,hybrid,position")
    ap.add_argument("--out", default="out/user12")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    todo = [(n, args.trials) for n in ORDER]
    if args.tasks:
        todo = [(n, int(t)) for n, t in (x.split("=") for x in args.tasks.split(","))]
    print("| task | mode | success | 95 % CI | time to goal mean / p95 (s) | peak force mean / max (N) | replans "
          "| failures |")
    print("|---|---|---|---|---|---|---|---|")
    for name, trials in todo:
        task = str(TASKS / f"{name}.yaml")
        plan = out / f"{name}.plan.json"
        extra = ["--resolution", RESOLUTION[name]] if name in RESOLUTION else []
        t0 = time.time()
        p = _cli("plan", task, "-q", "--no-cache", "-o", str(plan), *extra)
        t_plan = time.time() - t0
        if p.returncode != 0:
            print(f"| {name} | plan | exit {p.returncode}: {p.stderr.strip().splitlines()[-1]} |")
            continue
        doc_path = out / f"{name}.compare.json"
        t0 = time.time()
        c = _cli("compare", task, "--plan", str(plan), "--modes", args.modes, "--trials", str(trials),
                 "--seed", str(args.seed), "--jobs", "1", "-q", "--json", str(doc_path))
        t_cmp = time.time() - t0
        if c.returncode != 0:
            print(f"| {name} | compare | exit {c.returncode}: {c.stderr.strip().splitlines()[-1]} |")
            continue
        doc = json.loads(doc_path.read_text())
        for r in doc["rows"]:
            ttg, pf = r["time_to_goal"], r["peak_force"]
            t = "-" if ttg.get("mean") is None else f"{ttg['mean']:.2f} / {ttg['p95']:.2f}"
            fails = ", ".join(f"{k}: {v}" for k, v in r["failures"].items()) or "-"
            print(f"| {name} | {r['mode']} | {r['successes']}/{r['trials']} | {r['ci'][0]:.0%}-{r['ci'][1]:.0%} | {t} "
                  f"| {pf['mean']:.1f} / {pf['max']:.1f} | {r['replans']} | {fails} |")
        print(f"<!-- {name}: plan {t_plan:.1f} s, compare {t_cmp:.1f} s wall -->", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
