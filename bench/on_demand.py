"""The on-demand partition (issue 9, DESIGN.md §11) against the dense one on the shipped tasks.

For each translational task and each method (``dense``, ``on-demand``), in a fresh process
(so the peak memory is that case's alone): the analysis time per stage, the plan time, the
FCL queries, the LP solves and what was explored (grid cells labelled of the grid's, discovery
blocks), the PF-states and CGraph edges, and whether the two methods' state names and CGraph
edges are the same. No assertions: a table on stdout and, with ``--json``, the figures.

    .venv/bin/python bench/on_demand.py [--tasks block_corner_2d,peg_hole_2d,...] [--json out.json]
    .venv/bin/python bench/on_demand.py --tasks tests/data/rotation/block_corner_rz.yaml,peg_hole_3dof

A task is a name under ``tasks/`` or a path to a YAML file. The CPU time is the process's over
analyse and solve; "sound" is :func:`pfplan.solution.soundness` of the plan.
    .venv/bin/python bench/on_demand.py --family SEED,SLOTS,CORNERS

``--family`` compares the two methods on generated tasks instead (:func:`pfplan.families.family`:
random slots with chamfers and steps, corners with slanted walls), in this process: states,
whether the state names and CGraph edges agree, and the analysis times.

Both methods are deterministic (no random draw); ``--seed`` seeds numpy's global generator
anyway and is recorded.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TASKS = ["block_corner_2d", "peg_hole_2d", "chamfer_slot_2d", "block_corner_3d"]


def one(task_name: str, method: str, seed: int) -> dict:
    """Analyse and plan one task by one method, in this process."""
    import numpy as np

    from pfplan.pipeline import analyse, solve
    from pfplan.solution import soundness
    from pfplan.spec import load_task

    np.random.seed(seed)
    path = Path(task_name) if task_name.endswith(".yaml") else ROOT / "tasks" / f"{task_name}.yaml"
    task = load_task(path)
    task = dataclasses.replace(task, planning=dataclasses.replace(task.planning, method=method))
    t0, c0 = time.perf_counter(), time.process_time()
    an = analyse(task)
    t1 = time.perf_counter()
    sol = solve(an)
    t2, c2 = time.perf_counter(), time.process_time()
    explored = an.explored or {}
    return {
        "task": path.stem, "method": an.method, "analyse_s": t1 - t0, "plan_s": t2 - t1, "cpu_s": c2 - c0,
        "sound": soundness(an.space, sol) == [],
        "hypotheses": [h.name for h in an.cs.hypotheses],
        "stages_s": {k: v for k, v in an.timings.items()},
        "fcl_queries": int(an.cs.oracle.queries), "lp_solves": int(explored.get("lp_solves", 0)),
        "labelled": int(explored.get("cells", an.partition.sp_grid.size)),
        "grid_cells": int(an.partition.sp_grid.size),
        "blocks": int(explored.get("blocks", 0)),
        "states": sorted(s.name for s in an.partition.states),
        "edges": sorted(sorted(e) for e in an.cgraph.edges()),
        "solution_states": len(sol.states),
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def compare_family(seed: int, slots: int, corners: int) -> int:
    """Both methods on generated tasks: a table row per task."""
    from pfplan.families import family
    from pfplan.pipeline import analyse
    from pfplan.spec import task_from_dict

    print("| task | dense states | on-demand states | same names | same edges | dense s | on-demand s | LP solves |")
    print("|---|---|---|---|---|---|---|---|")
    for doc in family(seed, slots, corners):
        task = task_from_dict(doc)
        t0 = time.perf_counter()
        dense = analyse(dataclasses.replace(task, planning=dataclasses.replace(task.planning, method="dense")))
        t1 = time.perf_counter()
        mine = analyse(dataclasses.replace(task, planning=dataclasses.replace(task.planning, method="on-demand")))
        t2 = time.perf_counter()
        dn, mn = (sorted(s.name for s in a.partition.states) for a in (dense, mine))
        de, me = ({frozenset(e) for e in a.cgraph.edges()} for a in (dense, mine))
        print(f"| {doc['name']} | {len(dn)} | {len(mn)} | {'yes' if dn == mn else 'no'} | "
              f"{'yes' if de == me else 'no'} | {t1 - t0:.1f} | {t2 - t1:.1f} | {mine.explored['lp_solves']} |",
              flush=True)
        if dn != mn:
            print(f"|  | only dense: {' '.join(sorted(set(dn) - set(mn))) or '-'} | only on-demand: "
                  f"{' '.join(sorted(set(mn) - set(dn))) or '-'} | | | | | |")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default=",".join(TASKS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json")
    ap.add_argument("--one", nargs=2, metavar=("TASK", "METHOD"), help=argparse.SUPPRESS)
    ap.add_argument("--family", metavar="SEED,SLOTS,CORNERS")
    args = ap.parse_args(argv)
    if args.family:
        return compare_family(*(int(v) for v in args.family.split(",")))
    if args.one:
        print(json.dumps(one(*args.one, args.seed)))
        return 0
    rows = []
    for name in args.tasks.split(","):
        for method in ("dense", "on-demand"):
            out = subprocess.run([sys.executable, __file__, "--one", name, method, "--seed", str(args.seed)],
                                 check=True, capture_output=True, text=True).stdout
            rows.append(json.loads(out.strip().splitlines()[-1]))
    print(f"machine: {platform.node()}, {platform.processor() or platform.machine()}, python {platform.python_version()}")
    head = ("task", "method", "analyse s", "plan s", "CPU s", "sound", "FCL queries", "LP solves", "cells labelled / grid",
            "blocks", "PF-states", "CGraph edges", "SOLGraph", "peak MiB", "same as dense")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    dense = {}
    for r in rows:
        if r["method"] == "dense":
            dense[r["task"]] = r
        ref = dense.get(r["task"])
        same = "-" if r["method"] == "dense" else (
            "yes" if ref and r["states"] == ref["states"] and r["edges"] == ref["edges"] else "no")
        print(f"| {r['task']} | {r['method']} | {r['analyse_s']:.1f} | {r['plan_s']:.2f} | {r['cpu_s']:.1f} | "
              f"{'yes' if r['sound'] else 'NO'} | {r['fcl_queries']:,} | "
              f"{r['lp_solves']} | {r['labelled']:,} / {r['grid_cells']:,} | {r['blocks']} | {len(r['states'])} | "
              f"{len(r['edges'])} | {r['solution_states']} | {r['peak_rss_mib']:.0f} | {same} |")
    if args.json:
        Path(args.json).write_text(json.dumps({"seed": args.seed, "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
