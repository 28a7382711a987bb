"""Convex decomposition of mesh files: pieces, time, deviation, and the cached second read.

    .venv/bin/python bench/meshes.py [FILE.obj ...]     # default: tasks/meshes/*.obj

For each mesh: triangles, watertight, the method used, the number of convex pieces, the time of
the decomposition (fresh, in an empty cache folder), how far the pieces stand out of the mesh,
and the time of a second decomposition read from the on-disk cache. Also CoACD alone (the
fallback) at two thresholds, for comparison: pieces, time, deviation.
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
    args = ap.parse_args(argv)
    os.environ["PFPLAN_CACHE"] = tempfile.mkdtemp(prefix="pfplan-bench-meshes-")
    from pfplan.meshes import coacd_pieces, decompose, deviation, mesh_key, read_mesh

    files = args.files or sorted(str(p) for p in (ROOT / "tasks" / "meshes").glob("*.obj"))
    print("| mesh | triangles | watertight | method | pieces | decomposition (s) | deviation (µm) | cached read (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for f in files:
        info = read_mesh(f)
        key = mesh_key(f, 1.0, 1e-5)
        t0 = time.perf_counter()
        dec = decompose(info, 1e-5, key)
        fresh = time.perf_counter() - t0
        t0 = time.perf_counter()
        again = decompose(info, 1e-5, key)
        cached = time.perf_counter() - t0
        assert again.cached
        print(f"| {Path(f).name} | {len(info.triangles)} | {info.watertight} | {dec.method} | {len(dec.pieces)} | "
              f"{fresh:.3f} | {dec.deviation * 1e6:.3g} | {cached:.4f} |")
    if not args.no_coacd:
        print("\nCoACD alone:\n\n| mesh | threshold | pieces | time (s) | deviation (mm) |\n|---|---|---|---|---|")
        for f in files:
            info = read_mesh(f)
            if info.convex:
                continue
            for thr in (0.05, 0.02):
                t0 = time.perf_counter()
                pieces = coacd_pieces(info, thr)
                dt = time.perf_counter() - t0
                print(f"| {Path(f).name} | {thr} | {len(pieces)} | {dt:.2f} | {deviation(info, pieces) * 1e3:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
