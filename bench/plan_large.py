"""Stage times on a large state space: the 3-dof peg-in-hole with rotation (x y rz).

    PYTHONPATH=$PWD .venv/bin/python bench/plan_large.py [--task T.yaml] [--save-analysis A.pickle]
        [--analysis A.pickle] [--plan-json P.json] [--model-npz M.npz] [--no-plan]

The task (default ``/tmp/rot/peg_hole_3dof_bench.yaml``; rotational, so the planner's
refusal of rotational tasks is bypassed here) has about 1,400 PF-states and 7,000-8,000
CGraph edges. The script analyses it (or, with ``--analysis``, loads the partition,
frontiers and CGraph of an earlier ``--save-analysis`` and re-runs only the operators
stage), plans, and prints the seconds per stage. ``--plan-json`` writes the plan document
(:mod:`pfplan.plan_io`) and ``--model-npz`` the transition model's masks, to compare two
commits' results byte for byte. Wall seconds per stage, and the process's CPU seconds for
the stages timed here (operators with ``--analysis``, plan): on a shared machine compare CPU.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

DEFAULT_TASK = "/tmp/rot/peg_hole_3dof_bench.yaml"


def _allow_rotation() -> None:
    import pfplan.cache
    import pfplan.pipeline

    pfplan.pipeline.check_supported = lambda *a, **k: None
    if hasattr(pfplan.cache, "check_supported"):
        pfplan.cache.check_supported = lambda *a, **k: None


def _model_arrays(model) -> dict[str, np.ndarray]:
    """The transition model's masks as named arrays (successors, jam, exit per state)."""
    out = {}
    for s, succ in model.successors.items():
        for c, m in succ.items():
            out[f"succ/{s}/{c}"] = m
        out[f"jam/{s}"] = model.jam[s]
        out[f"exit/{s}"] = model.exit[s]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default=DEFAULT_TASK)
    ap.add_argument("--analysis", help="load this pickled analysis and re-run the operators stage only")
    ap.add_argument("--save-analysis", help="pickle the analysis here")
    ap.add_argument("--plan-json", help="write the plan document here")
    ap.add_argument("--model-npz", help="write the transition model's masks here")
    ap.add_argument("--no-plan", action="store_true", help="stop after the operators stage")
    args = ap.parse_args(argv)
    from pfplan import cache, pipeline, plan_io
    from pfplan.operators import build_transitions
    from pfplan.spec import load_task
    from pfplan.state_space import DenseStateSpace

    _allow_rotation()
    task = load_task(args.task)
    cpu = {}
    if args.analysis:
        an = cache.unpickle_with_scene(Path(args.analysis).read_bytes(), task)
        t0, c0 = time.perf_counter(), time.process_time()
        an.model = build_transitions(an.partition, an.cgraph, an.frontiers)
        an.space = DenseStateSpace(an.partition, an.cgraph, an.frontiers, an.model)
        an.timings = {"operators": time.perf_counter() - t0}
        cpu["operators"] = time.process_time() - c0
    else:
        an = pipeline.analyse(task)
        if args.save_analysis:
            Path(args.save_analysis).write_bytes(cache.pickle_without_scene(an, task))
    if args.model_npz:
        np.savez_compressed(args.model_npz, **_model_arrays(an.model))
    solgraph = "not planned"
    if not args.no_plan:
        c0 = time.process_time()
        sol = pipeline.solve(an)
        cpu["plan"] = time.process_time() - c0
        solgraph = f"SOLGraph {len(sol.states)} states"
        if args.plan_json:
            Path(args.plan_json).write_text(plan_io.dumps(plan_io.plan_document(an, sol)))
    print(f"{task.name}: {len(an.partition.states)} states, {an.cgraph.number_of_edges()} CGraph edges, "
          f"{solgraph}; wall " + ", ".join(f"{k} {v:.2f} s" for k, v in an.timings.items())
          + "; cpu " + ", ".join(f"{k} {v:.2f} s" for k, v in cpu.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
