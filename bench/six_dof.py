"""Six-dof labels merged at each level, and the plan on them (pfplan/on_demand/merged_labels.py, six_dof.py).

    PYTHONPATH=. nice .venv/bin/python bench/six_dof.py [--task tasks/cube_corner_6dof.yaml] [--cell 2.0] [--sub 2]

Explores the task's labels by rotation slices on a grid of ``--cell`` U (the six-dof method's grid is 2 U,
2 slices per cell), prints, for each merge level, the hypotheses met, their contacts, the distinct labels,
the SPs and the single-cell SPs; then, when the task is one the six-dof method plans (goal by contacts),
the PF-states, CGraph edges, SOLGraph states and soundness at the planner's level. No random draw.
"""

from __future__ import annotations

import argparse
import resource
import time

from pfplan.errors import UnsupportedTaskError
from pfplan.fcl_scene import Scene
from pfplan.on_demand.merged_labels import LEVELS, merge
from pfplan.on_demand.six_dof import (LEVEL, check_six_dof, explore_six_dof, graph_stages_six_dof,
                                      partition_six_dof)
from pfplan.planner import plan
from pfplan.solution import soundness
from pfplan.spec import load_task
from pfplan.state_space import DenseStateSpace


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--task", default="tasks/cube_corner_6dof.yaml")
    ap.add_argument("--cell", type=float, default=2.0, help="grid cell in U")
    ap.add_argument("--sub", type=int, default=2, help="rotation slices per grid cell")
    a = ap.parse_args()
    task = load_task(a.task)
    scene = Scene.from_task(task)
    t0, c0 = time.perf_counter(), time.process_time()
    slices, pairs, origin, cell = explore_six_dof(task, scene, a.cell, a.sub) if task.goal.region is None else \
        _explore_any_goal(task, scene, a.cell, a.sub)
    t1, c1 = time.perf_counter(), time.process_time()
    print(f"{a.task}: cell {a.cell} U, {a.sub} slices a cell; grid {pairs.ids.size:,} cells, labelled "
          f"{int((pairs.ids >= 0).sum()):,} in {pairs.waves} waves; slices {slices.slices_built}; "
          f"{t1 - t0:.1f} s wall, {c1 - c0:.1f} s CPU; FCL queries {scene.queries:,}")
    print("| level | hypotheses | contacts | distinct labels | SPs | single-cell SPs | largest label |")
    print("|---|---|---|---|---|---|---|")
    for level in LEVELS:
        m = merge(pairs, slices.keys, level, slices.moving, slices.env)
        used = {j for lab in m.grid.labels[1:] for j in lab}
        sizes = m.sizes()
        print(f"| {level} | {len(used):,} | {len(m.contacts):,} | {len(m.grid.labels) - 1:,} | {len(sizes):,} | "
              f"{int((sizes == 1).sum()):,} | {max((len(x) for x in m.grid.labels[1:]), default=0)} |")
    try:
        check_six_dof(task)
    except UnsupportedTaskError as exc:
        print(f"no plan: {exc}")
        return
    t2, c2 = time.perf_counter(), time.process_time()
    part, stats = partition_six_dof(task, scene, slices, pairs, origin, cell)
    t3 = time.perf_counter()
    fr, cg, model, times = graph_stages_six_dof(part, lambda name: None)
    t4 = time.perf_counter()
    space = DenseStateSpace(part, cg, fr, model)
    sol = plan(space)
    t5, c5 = time.perf_counter(), time.process_time()
    print(f"level {LEVEL}: {stats.hypotheses} hypotheses, {stats.surfaces} basic contacts, {len(part.sps)} SPs, "
          f"{len(part.states)} PF-states, {cg.number_of_edges()} CGraph edges, {len(part.dirs)} candidate directions; "
          f"SOLGraph {len(sol.states)} states, sound: {not soundness(space, sol)}; partition {t3 - t2:.1f} s, "
          f"CGraph + operators {t4 - t3:.1f} s, plan {t5 - t4:.2f} s wall ({c5 - c2:.1f} s CPU)")
    print(f"peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")


def _explore_any_goal(task, scene, cell_u, sub):
    """:func:`explore_six_dof` without the goal check (the labels of a task the planner refuses)."""
    from pfplan.on_demand.rotation_explore import explore
    from pfplan.on_demand.rotation_slices import RotationSlices
    from pfplan.partition_build import measurement_grid

    origin, cell, shape = measurement_grid(task, cell_u)
    slices = RotationSlices(task, scene.polytopes, origin, cell, sub=sub)
    return slices, explore(slices, scene, origin, cell, shape), origin, cell


if __name__ == "__main__":
    main()
