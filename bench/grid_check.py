"""Check the coarse-to-fine grid classification against asking every point (issue 8).

    .venv/bin/python bench/grid_check.py tasks/peg_hole_3dof.yaml [--parts 0 1 2]

For each environment part of a task: the contact space's sampling grid (its reach box),
classified by ``pfplan.boundary_search.classify_grid`` (certified clearances, blocks) and by
``Scene.colliding_many`` at every point; prints the points, the FCL queries each way, and
the number of points where they differ (it must be 0).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pfplan.boundary_search import classify_grid, reach_box  # noqa: E402
from pfplan.fcl_scene import Scene  # noqa: E402
from pfplan.spec import load_task  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("task")
    ap.add_argument("--parts", type=int, nargs="*")
    args = ap.parse_args(argv)
    task = load_task(args.task)
    scene = Scene.from_task(task)
    U = np.asarray(task.uncertainty.position)
    ws = np.asarray(task.workspace, dtype=float)
    domain = np.c_[ws[:, 0] - 1.5 * U, ws[:, 1] + 1.5 * U]
    step = task.planning.surface_step * task.planning.resolution * U
    bad = 0
    for part in args.parts if args.parts is not None else range(len(task.environment)):
        box = reach_box(task, part, domain)
        if box is None:
            continue
        axes = [np.arange(lo - step[i], hi + 2 * step[i], step[i]) for i, (lo, hi) in enumerate(box)]
        q0, t0 = scene.queries, time.perf_counter()
        fast = classify_grid(scene, part, axes, task.rotational)
        q1, t1 = scene.queries, time.perf_counter()
        pts = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
        full = scene.colliding_many(pts, part).reshape(fast.shape)
        q2, t2 = scene.queries, time.perf_counter()
        diff = int(np.count_nonzero(fast != full))
        bad += diff
        print(f"{task.name} part {part} ({task.environment[part].name}): {full.size:,} points, "
              f"{int(full.sum()):,} colliding; blocks {q1 - q0:,} queries {t1 - t0:.1f} s, "
              f"every point {q2 - q1:,} queries {t2 - t1:.1f} s; differing points {diff}", flush=True)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
