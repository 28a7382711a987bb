"""Generated rotating peg-in-hole tasks (x y rz, x z ry): plan each, run trials per mode, report.

    .venv/bin/python bench/rotating_families.py --rz 8 --ry 4 --trials 20 --seed 1 --jobs 1 --json out/rot_families.json

The members are ``pfplan.rotating_families.rotating_family(seed, rz, ry)``. Each is planned
(``pfplan.pipeline.analyse`` + ``solve``; refused with the reason, or checked for soundness) and
runs ``--trials`` trials in each mode with paired draws (trial k of every mode has the same
offsets and start), as ``bench/families.py`` does. Printed: per member the plan's CPU time, its
PF-states and SOLGraph states and the successes per mode; then the family's table per mode
(successes over all, the worst member), refusals, unsound plans and the failure reasons.
``--only NAME,NAME`` runs the named members alone (the draws stay those of the full family);
``--modes damping stiffness`` runs only those modes (the trials of each mode are the same either way).
``bench/family_task.py NAME --rz N --ry M`` writes a member to a YAML task file.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as pfplan.cli sets it for ``pfplan plan``

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from families import report, run_family  # noqa: E402  (bench/families.py)
from pfplan.spec import MODES  # noqa: E402


def member_rows(results: list[dict], modes: tuple = MODES) -> list[list[str]]:
    """One row per member: name, plan CPU, PF-states, SOLGraph, sound, successes per mode."""
    rows = []
    for r in results:
        if "refused" in r:
            rows.append([r["name"], f"{r['plan_cpu']:.1f}", "-", "-", "refused", *("-" for _ in modes)])
            continue
        rows.append([r["name"], f"{r['plan_cpu']:.1f}", str(r["states"]), str(r["solgraph"]),
                     "yes" if not r["problems"] else "NO",
                     *(f"{r['modes'][m]['successes']}/{r['modes'][m]['trials']}" for m in modes)])
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rz", type=int, default=8, help="generated x-y-rz members (default 8)")
    ap.add_argument("--ry", type=int, default=4, help="generated x-z-ry members (default 4)")
    ap.add_argument("--trials", type=int, default=20, help="trials per member and mode (default 20)")
    ap.add_argument("--seed", type=int, default=1, help="family and trial seed (default 1)")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    ap.add_argument("--only", default="", help="comma-separated member names to run (default: all)")
    ap.add_argument("--modes", nargs="+", choices=MODES, default=list(MODES), help="control modes to run (default all)")
    ap.add_argument("--json", help="write every member's results here")
    args = ap.parse_args(argv)

    from pfplan.report import table
    from pfplan.rotating_families import rotating_family

    docs = rotating_family(args.seed, args.rz, args.ry)
    if args.only:
        names = {d["name"] for d in docs}
        wanted = args.only.split(",")
        unknown = [n for n in wanted if n not in names]
        if unknown:
            print(f"--only: {', '.join(unknown)} not in rotating_family({args.seed}, {args.rz}, {args.ry}); "
                  f"expected names from {', '.join(sorted(names))}", file=sys.stderr)
            return 2
        docs = [d for d in docs if d["name"] in wanted]
    modes = tuple(m for m in MODES if m in args.modes)
    results, wall = run_family(docs, args.trials, args.seed, args.jobs, desc="members", modes=modes)
    print(table(member_rows(results, modes), ["member", "plan CPU (s)", "PF-states", "SOLGraph", "sound", *modes]))
    report(results, args.seed, args.trials, wall)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps({"seed": args.seed, "trials": args.trials, "rz": args.rz,
                                               "ry": args.ry, "tasks": results}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
