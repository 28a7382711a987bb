"""Six-dof exploration of SP labels from the start over rotation slices (pfplan/on_demand/rotation_explore.py).

    PYTHONPATH=. nice .venv/bin/python bench/explore_6dof.py [--task tasks/peg_hole_6dof.yaml] [--resolution 1.0]

No random draw. Prints the cells labelled against the grid, waves, slices built, hypotheses met, distinct
labels, SPs, time and peak memory.
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

from pfplan.fcl_scene import Scene
from pfplan.on_demand.rotation_explore import LabelGrid, explore
from pfplan.on_demand.rotation_slices import RotationSlices
from pfplan.partition_build import measurement_grid
from pfplan.spec import load_task


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--task", default="tasks/peg_hole_6dof.yaml")
    ap.add_argument("--resolution", type=float, default=1.0)
    ap.add_argument("--max-cells", type=int, default=None)
    a = ap.parse_args()
    task = load_task(a.task)
    scene = Scene.from_task(task)
    origin, cell, shape = measurement_grid(task, a.resolution)
    model = RotationSlices(task, scene.polytopes, origin, cell)
    t0, c0 = time.perf_counter(), time.process_time()
    grid = explore(model, scene, origin, cell, shape, a.max_cells)
    sp, n_sp = grid.sps()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    ids = grid.ids
    sizes = np.bincount(sp[sp >= 0].ravel()) if n_sp else np.zeros(0, int)
    print(f"SP sizes (cells): median {np.median(sizes):.0f}, mean {sizes.mean():.1f}, largest {sizes.max()}, "
          f"single-cell SPs {int(np.sum(sizes == 1)):,} of {n_sp:,}")
    used = {h for lab in grid.labels[1:] for h in lab}
    print(f"{a.task} resolution {a.resolution}: grid {'x'.join(map(str, shape))} = {ids.size:,} cells; "
          f"labelled {int(np.sum(ids >= 0)):,} in {grid.waves} waves ({int(np.sum(ids > 0)):,} non-empty, "
          f"{int(np.sum(ids == 0)):,} empty); slices built {model.slices_built}; hypotheses met in slices "
          f"{len(model.keys)}, in labels {len(used)}; distinct labels {len(grid.labels) - 1}; SPs {n_sp}; "
          f"largest label {max((len(x) for x in grid.labels[1:]), default=0)} hypotheses; "
          f"{wall:.1f} s wall, {cpu:.1f} s CPU; FCL queries {scene.queries:,}; "
          f"peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")
    for size, what in ((1, "surfaces only"), (2, "surfaces and pairs")):
        proj = {}
        for k, lab in enumerate(grid.labels[1:], start=1):
            proj[k] = frozenset(h for h in lab if len(model.keys[h]) <= size)
        names = {v: i + 1 for i, v in enumerate(sorted(set(proj.values()), key=sorted))}
        lut = np.zeros(len(grid.labels), dtype=np.int64)
        for k, v in proj.items():
            lut[k] = names[v]
        ids2 = np.where(ids > 0, lut[np.maximum(ids, 0)], ids)
        _, n2 = LabelGrid(ids=ids2).sps()
        print(f"labels restricted to {what}: {len(names)} distinct, {n2} SPs, largest "
              f"{max((len(v) for v in names), default=0)}")
    goal_floor = sum(1 for lab in grid.labels[1:] if any(model.keys[h][0][0] == 4 for h in lab))
    print(f"labels touching the floor (part 4): {goal_floor}")


if __name__ == "__main__":
    main()
