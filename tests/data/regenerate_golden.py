"""Regenerate the golden plan and results files that guard refactors.

    .venv/bin/python tests/data/regenerate_golden.py

Writes tests/data/golden/<task>.plan.json for every shipped task and
<task>.<mode>.results.json (2 trials, seed 3, wall-clock fields removed) for the
2-dof tasks. Run it only when a change is meant to alter plans or trials, and say
why in the commit message; tests/test_golden.py compares against these files.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from pfplan.spec import MODES

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = ROOT / "tests" / "data" / "golden"
PLAN_TASKS = ("block_corner_2d", "peg_hole_2d", "chamfer_slot_2d", "block_corner_3d")
TRIAL_TASKS = ("peg_hole_2d", "chamfer_slot_2d")
TRIALS, SEED = 2, 3
WALL_CLOCK = ("realtime_factor", "wall_time")


def pfplan(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "pfplan.cli", *args, "--quiet", "--no-cache"],
                   check=True, cwd=ROOT, stdout=subprocess.DEVNULL)


def plan(task: str, out: Path) -> None:
    pfplan("plan", f"tasks/{task}.yaml", "-o", str(out), "--force")


def results(task: str, plan_file: Path, mode: str, out: Path) -> None:
    pfplan("simulate", f"tasks/{task}.yaml", "--plan", str(plan_file), "--mode", mode,
           "--trials", str(TRIALS), "--seed", str(SEED), "--json", str(out), "--force")
    out.write_text(json.dumps(without_wall_clock(json.loads(out.read_text())), indent=1) + "\n")


def without_wall_clock(document):
    """The results document with the fields that depend on the machine's speed removed."""
    if isinstance(document, dict):
        return {k: without_wall_clock(v) for k, v in document.items() if k not in WALL_CLOCK}
    if isinstance(document, list):
        return [without_wall_clock(v) for v in document]
    return document


def main() -> None:
    GOLDEN.mkdir(parents=True, exist_ok=True)
    for task in PLAN_TASKS:
        plan(task, GOLDEN / f"{task}.plan.json")
        print("wrote", task, "plan")
    for task in TRIAL_TASKS:
        for mode in MODES:
            results(task, GOLDEN / f"{task}.plan.json", mode, GOLDEN / f"{task}.{mode}.results.json")
            print("wrote", task, mode, "results")


if __name__ == "__main__":
    main()
