"""Six-dof labels by rotation slices: cost per slice, and what halving the lattice changes.

    PYTHONPATH=. nice .venv/bin/python bench/rotation_slices.py [--task tasks/peg_hole_6dof.yaml] [--cells 400]

Draws ``--cells`` grid cells (seed 6) of the measurement grid at resolution 1.0, their rotations in one
grid cell (--rotation-cell, default 2,2,2: the cell holding rotation 0 in peg_hole_6dof), and labels
them with the lattice of one slice per grid cell (sub 1: 27 slices per box) and of two (sub 2: 125).
The fine lattice holds the coarse one's slices, so its labels hold the coarse ones: the figure is the
cell-hypothesis pairs it adds, against all of its pairs (a ratio within this run).
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

from pfplan.fcl_scene import Scene
from pfplan.on_demand.rotation_slices import RotationSlices
from pfplan.partition_build import measurement_grid
from pfplan.spec import load_task


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--task", default="tasks/peg_hole_6dof.yaml")
    ap.add_argument("--cells", type=int, default=400)
    ap.add_argument("--rotation-cell", default="2,2,2")
    ap.add_argument("--seed", type=int, default=6)
    a = ap.parse_args()
    task = load_task(a.task)
    scene = Scene.from_task(task)
    origin, cell, shape = measurement_grid(task, 1.0)
    rng = np.random.default_rng(a.seed)
    idx = np.stack([rng.integers(0, s, a.cells) for s in shape], axis=1)
    idx[:, 3:] = [int(v) for v in a.rotation_cell.split(",")]
    Q = origin + idx * cell
    out = {}
    for sub in (1, 2):
        m = RotationSlices(task, scene.polytopes, origin, cell, sub=sub)
        t0, c0 = time.perf_counter(), time.process_time()
        lab = m.labels(Q)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        keys = [{m.keys[h] for h in np.flatnonzero(r)} for r in lab]
        pieces = sum(len(s.hyp) for s in m.slices.values())
        out[sub] = keys
        print(f"sub {sub}: {m.slices_built} slices, {wall:.1f} s wall, {cpu:.1f} s CPU ({cpu / m.slices_built:.3f} s a slice), "
              f"{len(m.keys)} hypotheses met ({sum(len(k) == 1 for k in m.keys)} surfaces, "
              f"{sum(len(k) == 2 for k in m.keys)} pairs, {sum(len(k) == 3 for k in m.keys)} triples), "
              f"{pieces / m.slices_built:.0f} pieces a slice; cells with a contact {sum(bool(k) for k in keys)}/{len(Q)}, "
              f"mean label size {np.mean([len(k) for k in keys]):.1f}")
    coarse, fine = out[1], out[2]
    subset = all(c <= f for c, f in zip(coarse, fine))
    added = sum(len(f - c) for c, f in zip(coarse, fine))
    total = sum(len(f) for f in fine)
    changed = sum(c != f for c, f in zip(coarse, fine))
    print(f"halving: coarse labels within the fine ones: {subset}; pairs added {added} of {total} "
          f"({100 * added / max(total, 1):.1f} %); cells whose label changed {changed}/{len(Q)}")
    for size, what in ((1, "surfaces"), (2, "pairs"), (3, "triples")):
        a_k = sum(len({x for x in f - c if len(x) == size}) for c, f in zip(coarse, fine))
        t_k = sum(len({x for x in f if len(x) == size}) for f in fine)
        print(f"  {what}: added {a_k} of {t_k} ({100 * a_k / max(t_k, 1):.1f} %)")
    print(f"peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")


if __name__ == "__main__":
    main()
