"""Generate the meshes of ``tasks/mesh_peg_hole.yaml`` (run from the repository root):

    .venv/bin/python tasks/meshes/make_meshes.py

Millimetres in the code, metres in the files (the task reads them with ``scale`` 1).

* ``peg.obj``: a rectangular peg 16 x 12 mm, 30 mm long, its tip chamfered 1 mm x 45 deg;
  frame at the centre of its bottom face (z up).
* ``hole_block.obj``: a block 40 x 36 x 20 mm, top face at z = 0, with a rectangular blind
  hole 17 x 13 mm (0.5 mm clearance per side), 15 mm deep, its rim chamfered 6 mm x 45 deg.
  Built as a boolean difference with manifold3d, so it is watertight and not convex.
* ``peg_filleted.obj``, ``hole_block_filleted.obj`` (``--filleted``, not used by a shipped task): the
  peg with its four long edges and its chamfer's corners rounded, and the block with its hole's four
  inside edges and its rim chamfer's corners rounded, radius ``FILLET`` (0.05 mm, 8 facets per 90
  deg), as a CAD export gives them (212 and 228 triangles). Their fillets stand 0.02 mm off the sharp
  edges, below the task's default fillet tolerance (0.1 mm, a tenth of its 1 mm grid cell), so
  ``pfplan`` merges them into exactly the pieces of ``peg.obj`` and ``hole_block.obj``
  (``tests/test_fillets.py``, BENCHMARKS.md).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

PEG = (16.0, 12.0, 30.0)  #: mm: width x, width y, length z
PEG_CHAMFER = 1.0  #: mm
BLOCK = (40.0, 36.0, 20.0)  #: mm
CLEARANCE = 0.5  #: mm per side
DEPTH = 15.0  #: mm, hole depth
CHAMFER = 6.0  #: mm, rim chamfer (wider than the position uncertainty plus the workspace, so the peg never lands on the top face)
MM = 1e-3
FILLET = 0.05  #: mm, radius of the filleted peg's rounded edges


def _hull(points):
    import manifold3d

    return manifold3d.Manifold.hull_points(np.asarray(points, dtype=float))


def _rect(wx, wy, z):
    return [[sx * wx / 2, sy * wy / 2, z] for sx in (-1, 1) for sy in (-1, 1)]


def peg():
    wx, wy, length = PEG
    c = PEG_CHAMFER
    return _hull(_rect(wx - 2 * c, wy - 2 * c, 0.0) + _rect(wx, wy, c) + _rect(wx, wy, length))


def _rounded_rect(wx, wy, z, radius: float, segments: int = 8):
    """The corners of a wx x wy rectangle at height z, centred, rounded by ``radius`` (mm)."""
    half = [(-wx / 2, -wy / 2), (wx / 2, -wy / 2), (wx / 2, wy / 2), (-wx / 2, wy / 2)]
    return [[x, y, z] for x, y in rounded_polygon(half, radius, segments)]


def filleted_peg(radius: float = FILLET, segments: int = 8):
    """The peg with its long edges rounded by ``radius`` (mm): the hull of three rounded rectangles
    (tip, top of the chamfer, top), so the chamfer's corners are rounded cones."""
    wx, wy, length = PEG
    c = PEG_CHAMFER
    return _hull(_rounded_rect(wx - 2 * c, wy - 2 * c, 0.0, radius, segments)
                 + _rounded_rect(wx, wy, c, radius, segments) + _rounded_rect(wx, wy, length, radius, segments))


def filleted_hole_block(radius: float = FILLET, segments: int = 8):
    """The block with its hole's inside edges and its rim chamfer's corners rounded by ``radius`` (mm)."""
    import manifold3d

    bx, by, bz = BLOCK
    hx, hy = PEG[0] + 2 * CLEARANCE, PEG[1] + 2 * CLEARANCE
    block = manifold3d.Manifold.cube([bx, by, bz], center=True).translate([0.0, 0.0, -bz / 2])
    hole = _hull(_rounded_rect(hx, hy, -DEPTH, radius, segments) + _rounded_rect(hx, hy, 1.0, radius, segments))
    chamfer = _hull(_rounded_rect(hx, hy, -CHAMFER, radius, segments)
                    + _rounded_rect(hx + 2 * CHAMFER, hy + 2 * CHAMFER, 0.0, radius, segments)
                    + _rounded_rect(hx + 2 * CHAMFER + 2, hy + 2 * CHAMFER + 2, 1.0, radius, segments))
    return block - hole - chamfer


def hole_block():
    import manifold3d

    bx, by, bz = BLOCK
    hx, hy = PEG[0] + 2 * CLEARANCE, PEG[1] + 2 * CLEARANCE
    block = manifold3d.Manifold.cube([bx, by, bz], center=True).translate([0.0, 0.0, -bz / 2])
    hole = _hull(_rect(hx, hy, -DEPTH) + _rect(hx, hy, 1.0))
    chamfer = _hull(_rect(hx, hy, -CHAMFER) + _rect(hx + 2 * CHAMFER, hy + 2 * CHAMFER, 0.0)
                    + _rect(hx + 2 * CHAMFER + 2, hy + 2 * CHAMFER + 2, 1.0))
    return block - hole - chamfer


def rounded_polygon(points, radius: float, segments: int = 8) -> np.ndarray:
    """A simple polygon (k, 2), counter-clockwise, each corner rounded by a circular arc of ``radius``
    tangent to both edges (convex and concave corners alike), drawn with ``segments`` chords per
    90 degrees of turn (at least one). ``radius`` 0 gives the polygon back."""
    P = np.asarray(points, dtype=float)
    if radius <= 0:
        return P
    out = []
    for i in range(len(P)):
        prev, here, nxt = P[i - 1], P[i], P[(i + 1) % len(P)]
        u = (here - prev) / np.linalg.norm(here - prev)
        w = (nxt - here) / np.linalg.norm(nxt - here)
        turn = float(np.arctan2(u[0] * w[1] - u[1] * w[0], u @ w))  # > 0: a convex corner (left turn)
        t = radius * np.tan(abs(turn) / 2)
        left = np.array([-u[1], u[0]])
        centre = here - t * u + radius * (left if turn > 0 else -left)
        start = (here - t * u) - centre
        k = max(1, int(np.ceil(segments * abs(turn) / (np.pi / 2) - 1e-9)))
        for a in np.linspace(0.0, turn, k + 1):
            c, s = np.cos(a), np.sin(a)
            out.append(centre + [c * start[0] - s * start[1], s * start[0] + c * start[1]])
    return np.asarray(out)


def prism(polygon, height: float, z0: float = 0.0):
    """A manifold3d solid: the counter-clockwise polygon (k, 2) extruded along z from ``z0`` by ``height``."""
    import manifold3d

    return manifold3d.CrossSection([np.asarray(polygon, float).tolist()]).extrude(height).translate([0.0, 0.0, z0])


def write_obj(solid, path: Path, scale: float = MM, digits: int = 4) -> None:
    """An OBJ of a manifold3d solid, vertices rounded to ``digits`` decimals of a millimetre (float32
    noise off) and scaled (mm -> m)."""
    mesh = solid.to_mesh()
    verts = np.round(np.asarray(mesh.vert_properties, dtype=float)[:, :3], digits) * scale
    tris = np.asarray(mesh.tri_verts)
    lines = [f"# {path.name}: generated by tasks/meshes/make_meshes.py"]
    lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in verts]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in tris]
    path.write_text("\n".join(lines) + "\n")


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--filleted", action="store_true", help="also write peg_filleted.obj and hole_block_filleted.obj")
    args = ap.parse_args(argv)
    here = Path(__file__).resolve().parent
    write_obj(peg(), here / "peg.obj")
    write_obj(hole_block(), here / "hole_block.obj")
    if args.filleted:
        write_obj(filleted_peg(), here / "peg_filleted.obj", digits=6)
        write_obj(filleted_hole_block(), here / "hole_block_filleted.obj", digits=6)
    return 0


if __name__ == "__main__":
    sys.exit(main())
