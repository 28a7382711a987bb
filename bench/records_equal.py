"""Whether two source trees give the same trial records: ``pfplan simulate`` in each, every task and mode.

For each task (its golden plan, tests/data/golden) and control mode it runs ``pfplan simulate --trials N
--seed S --json`` with each tree on ``PYTHONPATH`` (fresh processes, so each imports its own files), drops
the wall-clock fields (``wall_time``, ``realtime_factor``) and compares the documents: every trial's
outcome, time to goal, peak force, replans, loop escapes, sequence of states, contacts, start and offset.

    .venv/bin/python bench/records_equal.py BASE_TREE NEW_TREE [--tasks peg_hole_2d,chamfer_slot_2d]
        [--modes damping,stiffness,hybrid] [--trials 20] [--seed 1] [--out DIR]

Prints one line per task and mode (``same`` or the first differing trial and fields) and exits 1 when
any differ. BASE_TREE can be an export of main (``git archive main | tar -x -C DIR``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from pfplan.trials import without_wall_clock

ROOT = Path(__file__).resolve().parents[1]


def simulate(tree: Path, task: str, mode: str, trials: int, seed: int, out: Path) -> dict:
    """``pfplan simulate`` of the golden plan of ``task`` with the code of ``tree``; its JSON, without wall clocks."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    plan = tree / "tests" / "data" / "golden" / f"{task}.plan.json"
    subprocess.run([sys.executable, "-m", "pfplan.cli", "simulate", str(tree / "tasks" / f"{task}.yaml"),
                    "--plan", str(plan), "--mode", mode, "--trials", str(trials), "--seed", str(seed),
                    "--json", str(out), "--quiet", "--force"], cwd=tree, env=env, check=True,
                   stdout=subprocess.DEVNULL)
    return without_wall_clock(json.loads(out.read_text()))


def first_difference(a: dict, b: dict) -> str | None:
    """Where two results documents differ first (a trial and its fields), or None."""
    ra, rb = a.get("runs"), b.get("runs")
    if isinstance(ra, list) and isinstance(rb, list):
        if len(ra) != len(rb):
            return f"{len(ra)} against {len(rb)} trials"
        for x, y in zip(ra, rb):
            if x != y:
                keys = sorted(k for k in set(x) | set(y) if x.get(k) != y.get(k))
                return f"trial {x.get('trial')}: {', '.join(keys)}"
    if a != b:
        keys = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
        return f"summary: {', '.join(keys)}"
    return None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("base", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--tasks", default="peg_hole_2d,chamfer_slot_2d")
    ap.add_argument("--modes", default="damping,stiffness,hybrid")
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path, default=None, help="keep the JSON files here (default: a temporary folder)")
    args = ap.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="records_equal_"))
    out.mkdir(parents=True, exist_ok=True)
    differ = 0
    for task in args.tasks.split(","):
        for mode in args.modes.split(","):
            docs = [simulate(tree.resolve(), task, mode, args.trials, args.seed,
                             out / f"{task}.{mode}.{side}.json") for side, tree in (("base", args.base), ("new", args.new))]
            where = first_difference(*docs)
            trials = docs[0].get("runs")
            ok = sum(bool(r.get("success")) for r in trials) if isinstance(trials, list) else "?"
            print(f"{task:16s} {mode:10s} {'same' if where is None else 'DIFFERENT: ' + where}  "
                  f"(successes {ok}/{args.trials})", flush=True)
            differ += where is not None
    return 1 if differ else 0


if __name__ == "__main__":
    raise SystemExit(main())
