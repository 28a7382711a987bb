"""Whether two source trees decide alike on a six-dof plan: ``bench/executor_6dof.py`` in each, trial by trial.

The six-dof companion of ``bench/records_equal.py``: for each mode it runs ``bench/executor_6dof.py TASK --plan
PLAN --mode M --first F --trials N --seed S --json`` with each tree on ``PYTHONPATH`` (fresh processes, so each
imports its own files; one after the other, never both at once), drops the wall-clock fields (``wall_time``,
``realtime_factor``) and the timings, and compares the documents: every trial's outcome, time to goal, peak
force, re-plans, loop escapes, sequence of states, contacts, start and offset. ``--new-args`` passes extra flags
to the new tree's runs (``--store``: read and write the run-time store; run twice to compare a warm store).

    .venv/bin/python bench/records_equal_6dof.py BASE_TREE NEW_TREE --task tasks/peg_hole_6dof.yaml --plan P
        [--modes damping,hybrid] [--first 0] [--trials 20] [--seed 1] [--out DIR] [--new-args=--store]

Prints one line per mode (``same`` or the first differing trial and fields, with both runs' CPU seconds) and
exits 1 when any differ.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.records_equal import first_difference  # noqa: E402
from pfplan.trials import without_wall_clock  # noqa: E402


def run(tree: Path, args, mode: str, out: Path, extra: list[str]) -> tuple[dict, float]:
    """The results document of ``tree``'s ``bench/executor_6dof.py`` (wall clocks and timings dropped) and its
    CPU seconds over the trials."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    subprocess.run([sys.executable, str(tree / "bench" / "executor_6dof.py"), str(Path(args.task).resolve()),
                    "--plan", str(Path(args.plan).resolve()), "--mode", mode, "--first", str(args.first),
                    "--trials", str(args.trials), "--seed", str(args.seed), "--json", str(out), *extra],
                   cwd=tree, env=env, check=True, stdout=subprocess.DEVNULL)
    doc = json.loads(out.read_text())
    cpu = sum(t["cpu"] for t in doc.pop("timing", []))
    return without_wall_clock(doc), cpu


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("base", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--task", required=True)
    ap.add_argument("--plan", required=True)
    ap.add_argument("--modes", default="damping,hybrid")
    ap.add_argument("--first", type=int, default=0)
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path, default=None, help="keep the JSON files here (default: a temporary folder)")
    ap.add_argument("--new-args", default="", help="extra flags of the new tree's runs, space-separated")
    args = ap.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="records_equal_6dof_"))
    out.mkdir(parents=True, exist_ok=True)
    differ = 0
    for mode in args.modes.split(","):
        base, cpu_base = run(args.base.resolve(), args, mode, out / f"{mode}.base.json", [])
        new, cpu_new = run(args.new.resolve(), args, mode, out / f"{mode}.new.json", args.new_args.split())
        where = first_difference(base, new)
        ok = sum(bool(r.get("success")) for r in base["runs"])
        print(f"{Path(args.task).stem:16s} {mode:10s} {'same' if where is None else 'DIFFERENT: ' + where}  "
              f"(successes {ok}/{args.trials}; CPU s base {cpu_base:.1f}, new {cpu_new:.1f})", flush=True)
        differ += where is not None
    return 1 if differ else 0


if __name__ == "__main__":
    raise SystemExit(main())
