"""Mesh parts (DESIGN.md §8): reading OBJ/STL files and splitting them into convex pieces.

A ``mesh`` part is used as what it is: a union of convex pieces, each an ``fcl.Convex`` for
the planner and a Drake ``Convex`` for the simulator (:mod:`models.scene`), never as its hull.

Choice of decomposition (measured with ``bench/meshes.py`` on ``tasks/meshes/hole_block.obj``, a
40 x 36 x 20 mm block with a 17 x 13 mm blind hole 15 mm deep, its rim chamfered 6 mm, 0.5 mm
clearance per side):

* **exact plane splits** (:func:`exact_pieces`, the default): a watertight polyhedral mesh is cut
  recursively along the planes of its own faces next to concave edges (manifold3d's robust
  ``split_by_plane``), choosing each time the plane that leaves the fewest such planes still cutting
  a non-convex half (then the least concavity), until each piece equals its hull. CAD parts made of
  planes (chamfers included) give exact pieces: 9 pieces in 0.24 s on the hole block, standing
  1.5e-12 µm out of it (choosing by least concavity alone gave about twice as many pieces).
* **CoACD** (``coacd``, the fallback for meshes the splits cannot handle: not watertight after
  filling holes, curved, too many pieces): approximate. On the hole block, thresholds 0.05 / 0.02
  gave 29 / 63 pieces in 16 / 38 s whose hulls stand 0.96 / 0.41 mm out of the mesh, into the
  hole: about the clearance, so the peg would jam or not fit. It is kept for curved or open
  meshes, and its result is checked like any other.

Every decomposition is checked against the mesh (:func:`deviation`): points sampled on the pieces
that lie outside the mesh (winding number < 1/2) may stand at most ``tolerance`` from its surface
(``planning.mesh_tolerance``, default 10 µm: a fiftieth of the shipped task's clearance and below
the 0-24 µm of an H7/h6 fit). A decomposition beyond it is refused with a one-line error.

Decompositions are cached on disk by the file's SHA-256, the scale, the tolerance and
:data:`METHOD_VERSION`, under ``<analysis cache>/meshes`` (:func:`pfplan.cache.cache_dir`), so a
second ``plan`` reads them back in milliseconds.

Before it is split, a mesh's fillets (strips of faces narrower than the part's ``fillet_tolerance``)
are merged into the sharp edges they round (:mod:`pfplan.fillets`; ``read_mesh``), and the pieces are
checked against the sharpened mesh; the moving part may be non-convex too (its pieces move together).

Units: metres after ``scale`` (a millimetre file takes ``scale: 0.001``); vertices in the shape frame.
"""

from __future__ import annotations

import hashlib
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pfplan.errors import GeometryError

#: bumped when the decomposition changes, so that cached pieces are rebuilt
METHOD_VERSION = "exact-split/2;coacd/1"
#: bumped when the merging of fillets (:mod:`pfplan.fillets`) changes
FILLET_VERSION = "sharpen/2"
#: most pieces the exact splits may give before the CoACD fallback is tried
MAX_PIECES = 64
SUFFIXES = (".obj", ".stl")


@dataclass(frozen=True)
class MeshInfo:
    """A mesh file as read: its triangles in metres, and what ``check`` prints about it."""

    path: str
    vertices: np.ndarray  #: (k, 3) in metres (after ``scale``), shape frame
    triangles: np.ndarray  #: (t, 3) vertex indices
    watertight: bool  #: the file's mesh: every edge shared by exactly two triangles, consistently wound
    convex: bool  #: the mesh equals its hull (within the tolerance)
    repaired: bool = False  #: not watertight in the file, made so by filling its holes (trimesh)
    file_triangles: int = 0  #: triangles in the file (before its fillets were merged)
    fillets: tuple = ()  #: :class:`pfplan.fillets.Fillet` per fillet found (merged into sharp edges or kept)

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) lowest and highest corner (m)."""
        return np.stack([self.vertices.min(axis=0), self.vertices.max(axis=0)])


@dataclass(frozen=True)
class Decomposition:
    """A mesh split into convex pieces."""

    pieces: tuple[np.ndarray, ...]  #: vertices of each convex piece, (k_i, 3), metres, shape frame
    method: str  #: "hull" (the mesh is convex), "exact-split" or "coacd"
    deviation: float  #: largest distance a piece stands out of the mesh (m), sampled
    seconds: float  #: time the decomposition took when it was made (s)
    cached: bool = False  #: read from the on-disk cache


def read_mesh(path: str | Path, scale: float = 1.0, fillet_tolerance: float = 0.0) -> MeshInfo:
    """Read an OBJ or STL file as triangles in metres, its fillets narrower than ``fillet_tolerance``
    (m) merged into sharp edges (:func:`pfplan.fillets.sharpen`; 0: as in the file).

    Raises
    ------
    GeometryError
        Missing, empty, unreadable, or not a triangle mesh; one line naming the file.
    """
    import trimesh

    path = Path(path)
    if not path.is_file():
        raise GeometryError(f"{path}: mesh file not found")
    if path.suffix.lower() not in SUFFIXES:
        raise GeometryError(f"{path}: not an OBJ or STL file (suffix {path.suffix!r})")
    if path.stat().st_size == 0:
        raise GeometryError(f"{path}: the mesh file is empty")
    try:
        mesh = trimesh.load(str(path), force="mesh", process=True)
    except Exception as exc:  # trimesh raises many kinds on garbage
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise GeometryError(f"{path}: not a readable mesh ({first})") from None
    faces = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
    verts = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=float).reshape(-1, 3) * scale
    if len(faces) == 0:
        raise GeometryError(f"{path}: no triangles in the file (is it a mesh?)")
    watertight, repaired = bool(mesh.is_watertight), False
    if not watertight:  # CAD exports often miss a few triangles: fill simple holes, fix winding
        trimesh.repair.fill_holes(mesh)
        trimesh.repair.fix_normals(mesh)
        if mesh.is_watertight:
            repaired = True
            faces = np.asarray(mesh.faces, dtype=np.int64)
            verts = np.asarray(mesh.vertices, dtype=float) * scale
    if np.linalg.matrix_rank(verts - verts.mean(axis=0), tol=1e-9 * max(np.ptp(verts), 1e-12)) < 3:
        raise GeometryError(f"{path}: the mesh encloses no volume (its vertices lie in a plane)")
    file_triangles, fillets = len(faces), ()
    if fillet_tolerance > 0 and mesh.is_watertight:
        from pfplan.fillets import sharpen

        verts, faces, fillets = sharpen(verts, faces, fillet_tolerance)
        if any(f.merged for f in fillets):
            mesh = trimesh.Trimesh(verts / scale, faces, process=False)
    hull_vol = _hull_volume(verts)
    vol = abs(float(mesh.volume)) * scale ** 3 if mesh.is_watertight else 0.0
    convex = bool(mesh.is_watertight) and hull_vol - vol <= 1e-6 * hull_vol
    return MeshInfo(path=str(path), vertices=verts, triangles=faces, watertight=watertight, convex=convex,
                    repaired=repaired, file_triangles=file_triangles, fillets=fillets)


def _hull_volume(points: np.ndarray) -> float:
    from scipy.spatial import ConvexHull

    return float(ConvexHull(points).volume)


# --------------------------------------------------------------------------- checks


def winding_number(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Generalized winding number of points (k, 3) about triangles (t, 3, 3): 1 inside, 0 outside.

    >>> cube = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    >>> hull = __import__("scipy.spatial", fromlist=["x"]).ConvexHull(cube)
    >>> winding_number(np.array([[0.5, 0.5, 0.5], [2.0, 0.5, 0.5]]), cube[hull.simplices]).round(6).__abs__().tolist()
    [1.0, 0.0]
    """
    out = np.zeros(len(points))
    for s in range(0, len(points), 256):
        p = points[s:s + 256]
        a, b, c = (tris[None, :, k] - p[:, None] for k in range(3))
        la, lb, lc = (np.linalg.norm(x, axis=2) for x in (a, b, c))
        det = np.einsum("ptk,ptk->pt", a, np.cross(b, c))
        den = (la * lb * lc + np.einsum("ptk,ptk->pt", a, b) * lc + np.einsum("ptk,ptk->pt", b, c) * la
               + np.einsum("ptk,ptk->pt", c, a) * lb)
        out[s:s + 256] = np.arctan2(det, den).sum(axis=1) / (2 * np.pi)
    return out


def distance_to_triangles(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """(k,) distance of each point (k, 3) to the nearest of the triangles (t, 3, 3)."""
    A, B, C = tris[:, 0], tris[:, 1], tris[:, 2]
    ab, ac = B - A, C - A
    n = np.cross(ab, ac)
    nn = np.maximum(np.einsum("tk,tk->t", n, n), 1e-300)
    d00, d01, d11 = (np.einsum("tk,tk->t", u, v) for u, v in ((ab, ab), (ab, ac), (ac, ac)))
    den = np.maximum(d00 * d11 - d01 * d01, 1e-300)
    best = np.full(len(points), np.inf)
    for s in range(0, len(points), 128):
        p = points[s:s + 128][:, None]
        ap = p - A
        h = np.einsum("ptk,tk->pt", ap, n) / nn
        v2 = ap - h[..., None] * n
        d20, d21 = np.einsum("ptk,tk->pt", v2, ab), np.einsum("ptk,tk->pt", v2, ac)
        v, w = (d11 * d20 - d01 * d21) / den, (d00 * d21 - d01 * d20) / den
        dist = np.where((v >= 0) & (w >= 0) & (v + w <= 1), np.abs(h) * np.sqrt(nn), np.inf)
        for P, Q in ((A, B), (B, C), (C, A)):
            pq = Q - P
            t = np.clip(np.einsum("ptk,tk->pt", p - P, pq) / np.maximum(np.einsum("tk,tk->t", pq, pq), 1e-300), 0, 1)
            dist = np.minimum(dist, np.linalg.norm(p - (P + t[..., None] * pq), axis=2))
        best[s:s + 128] = dist.min(axis=1)
    return best


def deviation(info: MeshInfo, pieces: tuple[np.ndarray, ...], samples: int = 400, seed: int = 0) -> float:
    """Largest distance (m) by which the pieces stand out of the mesh, over points sampled on them.

    Points on each piece's hull (its vertices, edge midpoints and ``samples`` random surface
    points) that lie outside the mesh (winding number below 1/2) are measured to the mesh's
    surface. A non-watertight mesh's winding number is approximate, and so is this.
    """
    from scipy.spatial import ConvexHull

    rng = np.random.default_rng(seed)
    tris = info.vertices[info.triangles]
    worst = 0.0
    for pts in pieces:
        hull = ConvexHull(pts)
        T = pts[hull.simplices]
        area = 0.5 * np.linalg.norm(np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]), axis=1)
        k = rng.choice(len(T), size=samples, p=area / area.sum())
        r1, r2 = rng.random(samples), rng.random(samples)
        flip = r1 + r2 > 1
        r1[flip], r2[flip] = 1 - r1[flip], 1 - r2[flip]
        surf = T[k, 0] + r1[:, None] * (T[k, 1] - T[k, 0]) + r2[:, None] * (T[k, 2] - T[k, 0])
        mids = 0.5 * (T[:, [0, 1, 2]] + T[:, [1, 2, 0]]).reshape(-1, 3)
        cand = np.vstack([pts, mids, surf])
        outside = np.abs(winding_number(cand, tris)) < 0.5
        if outside.any():
            worst = max(worst, float(distance_to_triangles(cand[outside], tris).max()))
    return worst


# --------------------------------------------------------------------------- decomposition


def _planes(info: MeshInfo, concave_only: bool) -> np.ndarray:
    """(p, 4) unit normal and offset ``n . x = d`` of the mesh's face planes (next to concave edges)."""
    import trimesh

    mesh = trimesh.Trimesh(info.vertices, info.triangles, process=True)
    faces = np.arange(len(mesh.faces))
    if concave_only and len(mesh.face_adjacency):
        faces = np.unique(mesh.face_adjacency[~mesh.face_adjacency_convex])
    n = mesh.face_normals[faces]
    d = np.einsum("ij,ij->i", n, mesh.triangles[faces, 0])
    size = float(np.ptp(info.vertices))
    out: list[np.ndarray] = []
    for ni, di in zip(n, d):
        if not any(abs(ni @ p[:3] - 1) < 1e-6 and abs(di - p[3]) < 1e-7 * size for p in out):
            out.append(np.r_[ni, di])
    return np.asarray(out).reshape(-1, 4)


def _manifold(info: MeshInfo):
    import manifold3d

    mesh = manifold3d.Mesh(vert_properties=np.asarray(info.vertices, np.float32),
                           tri_verts=np.asarray(info.triangles, np.uint32))
    solid = manifold3d.Manifold(mesh)
    if solid.status() != manifold3d.Error.NoError:
        raise GeometryError(f"{info.path}: manifold3d cannot use the mesh ({solid.status().name})")
    return solid


def _concavity(solid) -> float:
    return float(solid.hull().volume() - solid.volume())


def exact_pieces(info: MeshInfo, max_pieces: int = MAX_PIECES) -> tuple[np.ndarray, ...]:
    """Convex pieces of a watertight polyhedral mesh by recursive cuts along its own face planes.

    Each piece's vertices are snapped onto the intersection of the mesh planes they lie on, so
    faces that were coplanar in the mesh stay coplanar to double precision (manifold3d works in
    single precision).

    Raises
    ------
    GeometryError
        Not watertight, or more than ``max_pieces`` pieces needed, or a piece no plane can split.
    """
    solid = _manifold(info)
    planes = _planes(info, concave_only=True)
    all_planes = _planes(info, concave_only=False)
    size = float(np.ptp(info.vertices))
    vol_tol = 1e-7 * float(solid.hull().volume())
    todo, done = [solid], []
    while todo:
        piece = todo.pop()
        if _concavity(piece) <= vol_tol:
            done.append(piece)
            if len(done) > max_pieces:
                raise GeometryError(f"{info.path}: more than {max_pieces} convex pieces needed")
            continue
        verts = np.asarray(piece.to_mesh().vert_properties, float)[:, :3]
        best = None
        for p in planes:
            side = verts @ p[:3] - p[3]
            if side.max() < 1e-6 * size or side.min() > -1e-6 * size:
                continue
            a, b = piece.split_by_plane(p[:3].tolist(), float(p[3]))
            if a.is_empty() or b.is_empty():
                continue
            ca, cb = _concavity(a), _concavity(b)
            score = (_cutting(a, planes, size) * (ca > vol_tol) + _cutting(b, planes, size) * (cb > vol_tol), ca + cb)
            if best is None or score < best[0]:
                best = (score, a, b)
        if best is None:
            raise GeometryError(f"{info.path}: a non-convex piece that no face plane splits (curved surfaces?)")
        todo += [best[1], best[2]]
    return tuple(_snap(np.asarray(p.to_mesh().vert_properties, float)[:, :3], all_planes, size) for p in done)


def _cutting(piece, planes: np.ndarray, size: float) -> int:
    """How many of the planes cut the piece (vertices on both sides)."""
    v = np.asarray(piece.to_mesh().vert_properties, float)[:, :3]
    side = v @ planes[:, :3].T - planes[:, 3]
    return int(((side.max(axis=0) > 1e-6 * size) & (side.min(axis=0) < -1e-6 * size)).sum())


def _snap(verts: np.ndarray, planes: np.ndarray, size: float) -> np.ndarray:
    """Vertices moved onto the planes each lies on: the nearest point of their intersection (a
    corner for three planes, a line for two: a stray vertex on an edge becomes collinear)."""
    out = verts.copy()
    for i, v in enumerate(verts):
        on = planes[np.abs(planes[:, :3] @ v - planes[:, 3]) < 1e-5 * size]
        if len(on):
            out[i] = v - np.linalg.pinv(on[:, :3], rcond=1e-6) @ (on[:, :3] @ v - on[:, 3])
    return np.unique(out.round(12), axis=0)


def coacd_pieces(info: MeshInfo, threshold: float = 0.02) -> tuple[np.ndarray, ...]:
    """Convex pieces from CoACD (approximate; its preprocessing repairs non-manifold meshes)."""
    import coacd

    coacd.set_log_level("error")
    mode = "off" if info.watertight or info.repaired else "on"
    parts = coacd.run_coacd(coacd.Mesh(info.vertices, info.triangles), threshold=threshold, preprocess_mode=mode,
                            seed=0)
    return tuple(np.asarray(v, float) for v, _ in parts)


def decompose(info: MeshInfo, tolerance: float, key: str | None = None) -> Decomposition:
    """Split a mesh into convex pieces and check them (module docstring); cached by ``key``.

    Raises
    ------
    GeometryError
        The pieces stand out of the mesh by more than ``tolerance`` (m); the message says by how much.
    """
    path = _cache_path(key) if key else None
    if path is not None and path.is_file():
        try:
            with np.load(path) as z:
                k = int(z["count"])
                return Decomposition(pieces=tuple(z[f"piece_{i}"] for i in range(k)), method=str(z["method"]),
                                     deviation=float(z["deviation"]), seconds=float(z["seconds"]), cached=True)
        except Exception:  # a damaged entry: rebuild it
            path.unlink(missing_ok=True)
    t0 = time.perf_counter()
    if info.convex:
        pieces, method = (np.unique(info.vertices, axis=0),), "hull"
    else:
        try:
            pieces, method = exact_pieces(info), "exact-split"
        except GeometryError:
            pieces, method = coacd_pieces(info), "coacd"
    dev = deviation(info, pieces)
    seconds = time.perf_counter() - t0
    if dev > tolerance:
        kept = [f for f in info.fillets if not f.merged]
        fix = "repair the mesh (watertight, planar faces) or raise the tolerance"
        if kept:  # fillets kept as curved geometry are what the exact splits could not handle
            need = max(f.deviation for f in kept)
            fix = (f"its {len(kept)} fillet{'s' if len(kept) != 1 else ''} kept as real geometry "
                   + (f"would stand up to {need * 1e3:.3g} mm off their sharp edges: set the part's fillet_tolerance "
                      f"above that to merge them" if np.isfinite(need) else
                      "could not be merged: raise the part's fillet_tolerance") + ", or raise planning.mesh_tolerance")
        raise GeometryError(f"{info.path}: its {len(pieces)} convex pieces ({method}) stand {dev * 1e3:.3g} mm out of "
                            f"the mesh, more than planning.mesh_tolerance {tolerance * 1e3:.3g} mm; {fix}")
    dec = Decomposition(pieces=pieces, method=method, deviation=dev, seconds=seconds)
    if path is not None:
        _store(path, dec)
    return dec


def mesh_key(file: str, scale: float, tolerance: float, fillet_tolerance: float = 0.0) -> str:
    """The cache key of a mesh's decomposition: SHA-256 of its bytes, the scale, the tolerances and method."""
    h = hashlib.sha256(Path(file).read_bytes())
    h.update(f"\0scale={scale!r}\0tol={tolerance!r}\0{METHOD_VERSION}".encode())
    if fillet_tolerance:
        h.update(f"\0fillets={fillet_tolerance!r}/{FILLET_VERSION}".encode())
    return h.hexdigest()


def _cache_path(key: str) -> Path:
    from pfplan.cache import cache_dir

    return cache_dir() / "meshes" / f"{key}.npz"


def _store(path: Path, dec: Decomposition) -> None:
    """Write atomically (a temporary file renamed), so two processes do no harm."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
        np.savez(tmp, count=len(dec.pieces), method=dec.method, deviation=dec.deviation, seconds=dec.seconds,
                 **{f"piece_{i}": p for i, p in enumerate(dec.pieces)})
        os.replace(tmp, path)
    except OSError:
        pass  # a read-only cache: work without it
