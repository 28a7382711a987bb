"""Nearly coplanar C-obstacle faces in a six-dof task's rotation lattice (``minkowski.obstacle_facets``).

    .venv/bin/python bench/near_coplanar_faces.py tasks/peg_hole_6dof.yaml [--reach 3]

``obstacle_facets`` takes two hull facets as one face when their unit normals' dot product exceeds
``_SAME_FACE`` (within about 1.4e-6 rad) but takes the face's polygon from the points within ``REL_TOL``
of the first facet's plane only. This lists, per environment part, the lattice slices (indices -reach..reach
on each rotation axis) where a facet merged into a face has corners farther than that tolerance from the
first facet's plane (those corners are left out of the face's polygon): the slice, how far (m) and the angle
between the normals (rad).
"""

from __future__ import annotations

import argparse
import itertools
import sys
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pfplan.fcl_scene import Scene  # noqa: E402
from pfplan.kinematics import rot_rpy  # noqa: E402
from pfplan.on_demand import minkowski  # noqa: E402
from pfplan.on_demand.rotation_slices import RotationSlices  # noqa: E402
from pfplan.pfstates import measurement_grid  # noqa: E402
from pfplan.spec import load_task  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("task")
    ap.add_argument("--reach", type=int, default=3, help="lattice indices -reach..reach per rotation axis")
    args = ap.parse_args(argv)
    task = load_task(args.task)
    origin, cell, _ = measurement_grid(task, 2.0)
    slices = RotationSlices(task, Scene.from_task(task).polytopes, origin, cell, sub=2)
    names = [p.name for p in task.environment]
    lattice = list(itertools.product(range(-args.reach, args.reach + 1), repeat=3))
    found: dict[str, list] = {}
    for k in lattice:
        M = np.asarray(slices.moving.vertices, float) @ rot_rpy(*slices.rotation(k)).T
        for p, env in enumerate(slices.env):
            E = np.asarray(env.vertices, float)
            pts = (E[:, None, :] - M[None]).reshape(-1, 3)
            hull = ConvexHull(pts)
            tol = minkowski.REL_TOL * float(np.max(np.ptp(pts, axis=0)))
            kept, groups = [], []
            for eq, simplex in zip(hull.equations, hull.simplices):
                n = eq[:3] / np.linalg.norm(eq[:3])
                j = next((i for i, m in enumerate(kept) if float(n @ m) > minkowski._SAME_FACE), None)
                if j is None:
                    kept.append(n)
                    groups.append([(n, simplex)])
                else:
                    groups[j].append((n, simplex))
            for group in groups:
                n0 = group[0][0]
                h = pts @ n0
                off = max(float(h.max() - h[simplex].min()) for _, simplex in group)
                if off > tol:
                    angle = max(float(np.linalg.norm(np.cross(n, n0))) for n, _ in group)
                    found.setdefault(names[p], []).append((k, off, angle))
    print(f"{len(lattice)} lattice slices of {task.name}")
    for name, rows in found.items():
        print(f"{name}: {len(rows)} faces lose corners, e.g. " + "; ".join(
            f"slice {k}: {off:.2e} m off, normals {angle:.2e} rad apart" for k, off, angle in rows[:3]))
    if not found:
        print("no merged face loses a corner")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
