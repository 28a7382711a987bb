"""Regenerate the golden plan and results files that guard refactors.

    .venv/bin/python tests/data/regenerate_golden.py

Writes tests/data/golden/<task>.plan.json for every shipped task,
<task>.<mode>.results.json (2 trials, seed 3, wall-clock fields removed) for the
2-dof tasks, and machine.json, the floating-point fingerprint of the machine that
wrote them (:func:`fingerprint`: where it differs, tests/test_golden.py compares
within tolerances instead of byte for byte). Run it only when a change is meant to alter plans or trials, and say
why in the commit message; tests/test_golden.py compares against these files.
"""
from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

from pfplan.spec import MODES
from pfplan.trials import without_wall_clock

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = ROOT / "tests" / "data" / "golden"
PLAN_TASKS = ("block_corner_2d", "peg_hole_2d", "chamfer_slot_2d", "block_corner_3d")
TRIAL_TASKS = ("peg_hole_2d", "chamfer_slot_2d")
TRIALS, SEED = 2, 3
MACHINE = GOLDEN / "machine.json"


def fingerprint() -> str:
    """A hash of the bits of numpy's SIMD kernels (sin, cos, arctan2, exp, log, sqrt) and of
    OpenBLAS's products on fixed inputs: equal on two machines that compute the planner's and
    the executor's numbers alike; the golden files' last bits depend on these (numpy picks its
    kernels by CPU: AVX-512 or AVX2)."""
    import numpy as np

    x = np.random.default_rng(0).standard_normal((64, 64))
    parts = [np.sin(x), np.cos(x), np.arctan2(x, x.T), np.exp(x), np.log(np.abs(x) + 1), np.sqrt(np.abs(x)),
             x @ x, x @ x[0], np.linalg.norm(x, axis=1), np.random.default_rng(1).standard_normal(256)]
    h = hashlib.sha256()
    for a in parts:
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()[:16]


def pfplan(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "pfplan.cli", *args, "--quiet", "--no-cache"],
                   check=True, cwd=ROOT, stdout=subprocess.DEVNULL)


def plan(task: str, out: Path) -> None:
    pfplan("plan", f"tasks/{task}.yaml", "-o", str(out), "--force")


def results(task: str, plan_file: Path, mode: str, out: Path) -> None:
    pfplan("simulate", f"tasks/{task}.yaml", "--plan", str(plan_file), "--mode", mode,
           "--trials", str(TRIALS), "--seed", str(SEED), "--json", str(out), "--force")
    out.write_text(json.dumps(without_wall_clock(json.loads(out.read_text())), indent=1) + "\n")




def main() -> None:
    GOLDEN.mkdir(parents=True, exist_ok=True)
    MACHINE.write_text(json.dumps({"fingerprint": fingerprint()}) + "\n")
    for task in PLAN_TASKS:
        plan(task, GOLDEN / f"{task}.plan.json")
        print("wrote", task, "plan")
    for task in TRIAL_TASKS:
        for mode in MODES:
            results(task, GOLDEN / f"{task}.plan.json", mode, GOLDEN / f"{task}.{mode}.results.json")
            print("wrote", task, mode, "results")


if __name__ == "__main__":
    main()
