"""Plan time of one task, stage by stage in CPU time, and the plan file for a byte comparison.

    .venv/bin/python bench/plan_cpu.py TASK.yaml [-o PLAN.json]

Runs :func:`pfplan.pipeline.analyse` and :func:`pfplan.pipeline.solve` as ``pfplan plan`` does
(no cache), with each stage function timed by ``time.process_time`` (the CPU time of this
process: on a shared machine the wall times the pipeline records grow with the load, the CPU
times much less). Prints one line: wall and CPU of the whole plan, CPU per stage (dense: contact
space, partition, frontiers, CGraph, operators, plan; six dofs on demand: exploration, partition,
frontiers, exits, CGraph, operators, plan), peak RSS, the load average before and after, and the
sizes (with the on-demand exploration's counts: cells, slices, FCL queries, LP solves). ``-o`` writes the plan document exactly as ``pfplan plan TASK -o PLAN.json`` (seed 0),
for ``cmp`` against another commit's. Like ``pfplan plan``, it runs with one OpenBLAS thread
unless ``OPENBLAS_NUM_THREADS`` is set (``OPENBLAS_NUM_THREADS=2`` for the threaded figure).
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as pfplan.cli sets it for ``pfplan plan``

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import pfplan.pipeline as pipeline  # noqa: E402
from pfplan.plan_io import dumps, plan_document  # noqa: E402
from pfplan.spec import load_task  # noqa: E402

#: the stage functions the pipeline calls, by the name printed: (module, attribute)
STAGES = {"contact space": (pipeline, "build_contact_space"), "partition": (pipeline, "build_partition"),
          "cgraph": (pipeline, "build_cgraph"), "operators": (pipeline, "build_transitions"), "plan": (pipeline, "plan")}
#: the six-dof method's own stages (pfplan/on_demand/six_dof.py looks them up in its module when it runs)
SIX_DOF_STAGES = {"exploration": "explore_six_dof", "partition": "partition_six_dof", "frontiers": "frontiers_on_faces",
                  "exits": "exit_normals"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("task", type=Path)
    ap.add_argument("-o", "--output", type=Path, default=None, help="write the plan document here")
    args = ap.parse_args()
    cpu: dict[str, float] = {}

    def timed(label, f):
        def call(*a, **k):
            c = time.process_time()
            try:
                return f(*a, **k)
            finally:
                cpu[label] = cpu.get(label, 0.0) + time.process_time() - c
        return call

    for label, (module, attr) in STAGES.items():  # the names pipeline.py looks up when it runs
        setattr(module, attr, timed(label, getattr(module, attr)))
    # graph_stages takes the dense frontiers as a default argument, bound when it was defined
    pipeline.graph_stages.__kwdefaults__["frontiers_of"] = timed("frontiers", pipeline.graph_stages.__kwdefaults__["frontiers_of"])
    task = load_task(args.task)
    if pipeline.planning_method(task) == "on-demand" and task.n == 6:
        import pfplan.on_demand.six_dof as six_dof

        for label, attr in SIX_DOF_STAGES.items():
            setattr(six_dof, attr, timed(label, getattr(six_dof, attr)))
    load0 = os.getloadavg()[0]
    t0, c0 = time.perf_counter(), time.process_time()
    an = pipeline.analyse(task)
    sol = pipeline.solve(an)
    wall, total = time.perf_counter() - t0, time.process_time() - c0
    print(f"{args.task.stem}: plan {wall:.1f} s wall, {total:.1f} s CPU ("
          + ", ".join(f"{k} {v:.1f}" for k, v in cpu.items())
          + f" s CPU); peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB; load "
          f"{load0:.1f}-{os.getloadavg()[0]:.1f}; {len(an.partition.states)} PF-states, "
          f"{an.cgraph.number_of_edges()} CGraph edges, SOLGraph {len(sol.states)}; "
          + (f"{an.cs.fcl_queries:,} FCL queries" if an.explored is None else
             ", ".join(f"{k.replace('_', ' ')} {v:,}" for k, v in an.explored.items())),
          flush=True)
    if args.output:
        args.output.write_text(dumps(plan_document(an, sol, seed=0)))


if __name__ == "__main__":
    main()
