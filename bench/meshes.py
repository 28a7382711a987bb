"""Convex decomposition of mesh files: pieces, time, deviation, and the cached second read.

    .venv/bin/python bench/meshes.py [FILE.obj ...] [--fillet-tolerance M]   # default: tasks/meshes/*.obj

For each mesh: triangles, watertight, the method used, the number of convex pieces, the time of
the decomposition (fresh, in an empty cache folder), how far the pieces stand out of the mesh,
and the time of a second decomposition read from the on-disk cache. Also CoACD alone (the
fallback) at two thresholds, for comparison: pieces, time, deviation.

Fillets (``--fillet-tolerance``, default 1e-4 m: the shipped mesh task's default, a tenth of its
1 mm grid cell): per mesh, the time to read it with and without merging its fillets
(:func:`pfplan.fillets.sharpen`, best of 3), the fillets found and merged, the triangles left, the
largest deviation of a merged fillet, and the time to build the part's features (its merged
polytope) from the pieces, and what the exact splits make of the mesh as the file has it (without
merging). Without FILE arguments a generated block with every edge and corner
rounded 0.05 mm (716 triangles) is added to this table.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="*")
    ap.add_argument("--no-coacd", action="store_true", help="skip the CoACD comparison")
    ap.add_argument("--fillet-tolerance", type=float, default=1e-4, help="m (default 1e-4)")
    args = ap.parse_args(argv)
    os.environ["PFPLAN_CACHE"] = tempfile.mkdtemp(prefix="pfplan-bench-meshes-")
    from pfplan.meshes import coacd_pieces, decompose, deviation, mesh_key, read_mesh

    files = args.files or sorted(str(p) for p in (ROOT / "tasks" / "meshes").glob("*.obj"))
    print("| mesh | triangles | watertight | method | pieces | decomposition (s) | deviation (µm) | cached read (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for f in files:
        info = read_mesh(f, fillet_tolerance=args.fillet_tolerance)  # as the planner reads it
        key = mesh_key(f, 1.0, 1e-5, args.fillet_tolerance)
        t0 = time.perf_counter()
        dec = decompose(info, 1e-5, key)
        fresh = time.perf_counter() - t0
        t0 = time.perf_counter()
        again = decompose(info, 1e-5, key)
        cached = time.perf_counter() - t0
        assert again.cached
        print(f"| {Path(f).name} | {info.file_triangles} | {info.watertight} | {dec.method} | {len(dec.pieces)} | "
              f"{fresh:.3f} | {dec.deviation * 1e6:.3g} | {cached:.4f} |")
    _fillets(files + ([] if args.files else [_rounded_block()]), args.fillet_tolerance)
    if not args.no_coacd:
        print("\nCoACD alone:\n\n| mesh | threshold | pieces | time (s) | deviation (mm) |\n|---|---|---|---|---|")
        for f in files:
            info = read_mesh(f, fillet_tolerance=args.fillet_tolerance)
            if info.convex or info.fillets:  # CoACD on the mesh as the planner splits it; none for filleted ones
                continue
            for thr in (0.05, 0.02):
                t0 = time.perf_counter()
                pieces = coacd_pieces(info, thr)
                dt = time.perf_counter() - t0
                print(f"| {Path(f).name} | {thr} | {len(pieces)} | {dt:.2f} | {deviation(info, pieces) * 1e3:.3f} |")
    return 0


def _fillets(files: list[str], tolerance: float) -> None:
    from pfplan.features import PiecewisePolytope, Polytope
    from pfplan.errors import GeometryError
    from pfplan.meshes import decompose, exact_pieces, read_mesh

    print(f"\nFillets (tolerance {tolerance * 1e3:g} mm):\n")
    print("| mesh | triangles | read (s) | read + merge fillets (s) | fillets merged / found | triangles left | "
          "largest deviation (µm) | pieces | features (s) | exact splits without merging |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for f in files:
        plain = min(_timed(lambda: read_mesh(f))[0] for _ in range(3))
        runs = [_timed(lambda: read_mesh(f, fillet_tolerance=tolerance)) for _ in range(3)]
        sharp_s, info = min(runs, key=lambda r: r[0])
        dec = decompose(info, 1e-5)
        feat_s, _ = _timed(lambda: Polytope.from_points(dec.pieces[0]) if len(dec.pieces) == 1
                           else PiecewisePolytope.from_pieces(list(dec.pieces)))
        merged = [x for x in info.fillets if x.merged]
        dev = max((x.deviation for x in merged), default=0.0)
        raw = read_mesh(f)
        try:
            t0 = time.perf_counter()
            without = "hull, 1 piece" if raw.convex else f"{len(exact_pieces(raw))} pieces"
        except GeometryError as exc:
            without = "refused: " + str(exc).split(": ", 1)[1]
        without += f" ({time.perf_counter() - t0:.2f} s)"
        print(f"| {Path(f).name} | {info.file_triangles} | {plain:.3f} | {sharp_s:.3f} | {len(merged)} / "
              f"{len(info.fillets)} | {len(info.triangles)} | {dev * 1e6:.3g} | {len(dec.pieces)} | {feat_s:.4f} | "
              f"{without} |")


def _rounded_block(radius_mm: float = 0.05) -> str:
    """A 16 x 12 x 30 mm block with every edge and corner rounded (hull of 8 spheres of 32 segments),
    written to a temporary OBJ (metres): the worst case of a CAD export, all fillets one connected strip."""
    import manifold3d
    import numpy as np

    r = radius_mm
    spheres = [manifold3d.Manifold.sphere(r, 32).translate([sx * (8 - r), sy * (6 - r), sz * (15 - r)])
               for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    mesh = manifold3d.Manifold.batch_hull(spheres).to_mesh()
    v = np.asarray(mesh.vert_properties, float)[:, :3] * 1e-3
    path = Path(tempfile.mkdtemp(prefix="pfplan-bench-fillets-")) / "rounded_block_generated.obj"
    path.write_text("\n".join([f"v {a:.10g} {b:.10g} {c:.10g}" for a, b, c in v]
                              + [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in np.asarray(mesh.tri_verts)]) + "\n")
    return str(path)


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


if __name__ == "__main__":
    sys.exit(main())
