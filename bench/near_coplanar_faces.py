"""Nearly coplanar C-obstacle faces in a six-dof task's rotation lattice (``minkowski.obstacle_facets``).

    .venv/bin/python bench/near_coplanar_faces.py tasks/peg_hole_6dof.yaml [--reach 3]

``obstacle_facets`` takes two hull facets as one face when their unit normals' dot product exceeds
``_SAME_FACE`` (within about 1.4e-6 rad). This groups the hull's facets the same way (on its own) and lists,
per environment part, the lattice slices (indices -reach..reach on each rotation axis) where a merged facet
has corners farther than ``REL_TOL`` from the first facet's plane (nearly coplanar faces): the slice, how far
(m) and the angle between the normals (rad); and, of those, the faces *lossy* in ``obstacle_facets``'s
output: a merged facet's corner outside the face's polygon (by more than that tolerance, in the face's
plane). Before the fix of 2026-12-24 every nearly coplanar face was lossy (its polygon had the points near
the first facet's plane only); after it none should be.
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
from pfplan.partition_build import measurement_grid  # noqa: E402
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
            faces = minkowski.obstacle_facets(env, slices.moving, p, rot_rpy(*slices.rotation(k)))
            for group in groups:
                n0 = group[0][0]
                h = pts @ n0
                off = max(float(h.max() - h[simplex].min()) for _, simplex in group)
                if off > tol:
                    angle = max(float(np.linalg.norm(np.cross(n, n0))) for n, _ in group)
                    face = max(faces, key=lambda f: float(f.normal @ n0))
                    corners = pts[np.unique(np.concatenate([simplex for _, simplex in group]))]
                    lossy = _outside(corners, face.polygon, n0) > tol
                    found.setdefault(names[p], []).append((k, off, angle, lossy))
    print(f"{len(lattice)} lattice slices of {task.name}")
    lossy_total = 0
    for name, rows in found.items():
        lossy = sum(row[3] for row in rows)
        lossy_total += lossy
        print(f"{name}: {len(rows)} nearly coplanar faces (corners up to {max(r[1] for r in rows):.2e} m off the "
              f"kept plane), {lossy} lossy, e.g. " + "; ".join(
                  f"slice {k}: {off:.2e} m off, normals {angle:.2e} rad apart" for k, off, angle, _ in rows[:3]))
    print(f"lossy faces: {lossy_total}")
    return 0


def _outside(points: np.ndarray, polygon: np.ndarray, n: np.ndarray) -> float:
    """How far (m) the farthest of ``points`` (k, 3) lies past an edge of the convex ``polygon`` (m, 3, in order
    round it), both projected on the plane of normal ``n``; 0 or less when all are inside."""
    u = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    P, Q = np.c_[polygon @ u, polygon @ v], np.c_[points @ u, points @ v]
    edges = np.roll(P, -1, axis=0) - P
    outward = np.c_[edges[:, 1], -edges[:, 0]]
    outward /= np.linalg.norm(outward, axis=1)[:, None]
    if np.mean(((P.mean(axis=0) - P) * outward).sum(axis=1)) > 0:  # clockwise: flip
        outward = -outward
    return float(((Q[:, None, :] - P[None]) * outward[None]).sum(axis=2).max())


if __name__ == "__main__":
    raise SystemExit(main())
