"""Hybrid on rotating pegs: the plan's 3-dof hybrid specs against the run-time ones, on one plan, paired.

    PYTHONPATH=. PFPLAN_CACHE=/tmp/pfcache-hyb8b nice .venv/bin/python bench/rotating_hybrid.py \\
        --rz 8 --ry 4 --seed 1 --trials 20 --dir /tmp/hyb8b --spec plan --json /tmp/hyb8b/plan.json
    ... --spec run-time --json /tmp/hyb8b/run-time.json
    .venv/bin/python bench/rotating_hybrid.py --pair /tmp/hyb8b/plan.json /tmp/hyb8b/run-time.json
    ... --tasks tasks/peg_hole_3dof.yaml tasks/peg_tilt_3dof.yaml --trials 100 ...

Each member of ``pfplan.rotating_families.rotating_family(seed, rz, ry)`` (``--only NAME,NAME`` for some)
is written to ``--dir/NAME.yaml`` (``--tasks FILE ...``: shipped task files instead) and planned once
(:func:`pfplan.cache.analyse_cached` and ``solve``; the plan CPU seconds, soundness and the plan file
``--dir/NAME.plan.json``; a plan file already there is read back instead, so both ``--spec`` runs execute
the same plan). Then trials ``--first .. --first+--trials-1`` of ``--seed`` run in hybrid with the chosen
spec: ``plan`` (the plan's specs, :func:`pfplan.control_specs.specs_for`) or ``run-time``
(:mod:`pfplan.rotating_hybrid`). Each member's trial outcomes go to ``--json`` as they end; ``--pair A B``
prints the paired table with McNemar's exact p-value (:func:`pfplan.stats.mcnemar_exact`).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from family_task import document_yaml  # noqa: E402  (bench/family_task.py)


def planned(path: Path, plan_path: Path) -> tuple:
    """``(analysis, operators, facts)`` of the task file ``path``: planned now (and written to ``plan_path``)
    unless that plan file exists; ``facts`` has the plan CPU seconds, PF-states, SOLGraph states, problems."""
    from pfplan.cache import analyse_cached
    from pfplan.pipeline import solve
    from pfplan.plan_io import dumps, plan_document, read_plan
    from pfplan.run_operators import Operators
    from pfplan.solution import soundness
    from pfplan.spec import load_task

    task = load_task(str(path))
    c0 = time.process_time()
    an, _ = analyse_cached(task)
    facts = {"states": len(an.partition.states)}
    if not plan_path.exists():
        sol = solve(an)
        facts.update(plan_cpu=time.process_time() - c0, solgraph=len(sol.states), problems=soundness(an.space, sol),
                     unavoidable_loops=sum(lp.kind == "repetitive" for lp in sol.loops))
        plan_path.write_text(dumps(plan_document(an, sol)))
    return an, Operators.from_plan(an, read_plan(plan_path, task)), facts


def run_member(path: Path, plan_path: Path, spec: str, first: int, trials: int, seed: int) -> dict:
    """Plan (or read the plan of) one task file and run its hybrid trials with ``spec`` (module doc)."""
    import pfplan.rotating_hybrid as rh
    from models.runner import run_one
    from pfplan.errors import PfplanError
    from pfplan.trials import draw_trial

    rh.RUN_TIME_HYBRID = spec == "run-time"
    out = {"name": path.stem, "spec": spec}
    try:
        an, ops, facts = planned(path, plan_path)
    except PfplanError as exc:
        return {**out, "refused": str(exc)}
    out.update(facts)
    runs = []
    for i in range(first, first + trials):
        rec, _ = run_one(an, ops, "hybrid", draw_trial(an.task, seed, i))
        runs.append({"trial": i, "success": bool(rec["success"]), "reason": rec.get("reason"),
                     "states": list(rec.get("states", []))[-4:]})
    out["runs"] = runs
    out["successes"] = sum(r["success"] for r in runs)
    return out


def pair(a_path: str, b_path: str) -> None:
    from pfplan.report import table
    from pfplan.stats import discordant, mcnemar_exact

    a, b = (json.loads(Path(p).read_text()) for p in (a_path, b_path))
    rows, all_a, all_b = [], [], []
    for ra in a["members"]:
        rb = next((r for r in b["members"] if r["name"] == ra["name"]), None)
        if rb is None or "runs" not in ra or "runs" not in rb:
            continue
        ta = {r["trial"]: r for r in ra["runs"]}
        tb = {r["trial"]: r for r in rb["runs"]}
        common = sorted(set(ta) & set(tb))
        xa, xb = [ta[i]["success"] for i in common], [tb[i]["success"] for i in common]
        all_a += xa
        all_b += xb
        lost, won = discordant(xa, xb)
        fails = lambda t: ", ".join(f"{i} {t[i]['reason']}" for i in common if not t[i]["success"]) or "-"
        rows.append([ra["name"], f"{sum(xa)}/{len(xa)}", f"{sum(xb)}/{len(xb)}", f"{lost}/{won}",
                     f"{mcnemar_exact(xa, xb):.3g}", fails(ta), fails(tb)])
    lost, won = discordant(all_a, all_b)
    rows.append(["all", f"{sum(all_a)}/{len(all_a)}", f"{sum(all_b)}/{len(all_b)}", f"{lost}/{won}",
                 f"{mcnemar_exact(all_a, all_b):.3g}", "", ""])
    print(table(rows, ["member", a["spec"], b["spec"], "only A / only B", "McNemar p", "A fails", "B fails"]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rz", type=int, default=8)
    ap.add_argument("--ry", type=int, default=4)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--first", type=int, default=0)
    ap.add_argument("--only", default="", help="comma-separated member names (default: all)")
    ap.add_argument("--tasks", nargs="+", help="task files to run instead of the family")
    ap.add_argument("--dir", default="/tmp/hyb8b")
    ap.add_argument("--spec", choices=("plan", "run-time"), default="run-time")
    ap.add_argument("--json")
    ap.add_argument("--pair", nargs=2, metavar=("A", "B"))
    args = ap.parse_args(argv)
    if args.pair:
        pair(*args.pair)
        return 0
    folder = Path(args.dir)
    folder.mkdir(parents=True, exist_ok=True)
    if args.tasks:
        paths = [Path(t) for t in args.tasks]
    else:
        from pfplan.rotating_families import rotating_family

        docs = rotating_family(args.seed, args.rz, args.ry)
        if args.only:
            wanted = args.only.split(",")
            unknown = [n for n in wanted if n not in {d["name"] for d in docs}]
            if unknown:
                print(f"--only: {', '.join(unknown)} not in rotating_family({args.seed}, {args.rz}, {args.ry}); "
                      f"expected names from {', '.join(d['name'] for d in docs)}", file=sys.stderr)
                return 2
            docs = [d for d in docs if d["name"] in wanted]
        paths = []
        for d in docs:
            p = folder / f"{d['name']}.yaml"
            text = document_yaml(d)
            if not p.exists() or p.read_text() != text:
                p.write_text(text)
            paths.append(p)
    doc = {"seed": args.seed, "spec": args.spec, "members": []}
    for p in paths:
        r = run_member(p, folder / f"{p.stem}.plan.json", args.spec, args.first, args.trials, args.seed)
        doc["members"].append(r)
        print(json.dumps({k: v for k, v in r.items() if k != "runs"}), flush=True)
        if "runs" in r:
            print("  fails:", [(x["trial"], x["reason"], x["states"]) for x in r["runs"] if not x["success"]], flush=True)
        if args.json:
            Path(args.json).write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
