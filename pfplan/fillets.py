"""Fillets of a mesh part (issue 10): narrow facets that round an edge are merged into the sharp edge.

A CAD part with rounded edges comes as a mesh whose fillet of radius ``r`` is a strip of narrow
planar facets. Taken literally, each facet is a face, each facet edge an edge: a filleted block
has many more basic contacts (DESIGN.md §3) than the sharp one, and more C-surfaces and PF-states
that differ by less than the planner can resolve. :func:`sharpen` treats such a strip as part of
the edge it rounds:

* a *face* is a connected set of coplanar triangles; it is *narrow* when its width (the least
  distance between two parallel lines enclosing it, in its plane) is below ``tolerance``;
* a connected set of narrow faces is a *fillet*; its *adjoining faces* are the wide faces that share
  a vertex with it;
* every vertex of a fillet is moved onto the intersection of the adjoining planes it lies within
  ``3 * tolerance`` of (a line for an edge, a point for a corner): the adjoining faces are
  extended to their sharp edge and the fillet's facets collapse;
* the *deviation* (how far the sharp surface stands from the mesh's, and the mesh's from it,
  measured at the corners, edge midpoints and centroids of the fillet's triangles before and after
  the collapse) must be at most ``tolerance``; otherwise, or when
  the adjoining faces do not meet in an edge (a narrow step between parallel faces), or when the
  collapsed mesh is not watertight, the fillet is **kept** as real geometry and reported so.

A 90° fillet of radius ``r`` stands ``(sqrt(2) - 1) r = 0.41 r`` from its sharp edge and its
facets are narrower than ``r``: a fillet of radius below the tolerance is merged, one above
``2.4 x`` the tolerance is kept. A narrow chamfer is a one-facet fillet and is merged the same way.
The sharp corners' coordinates are then snapped to the file's own values within ``1e-9`` of the
part's size (:func:`_snap_to_file`), so that a filleted CAD part gives the sharp part bit for bit.
The sharp part differs from the real one by at most ``tolerance``. The planner and the simulator
(``models.scene``) both use the sharp part (the same convex pieces), as for any mesh.

The tolerance is the mesh part's ``fillet_tolerance`` (task file), by default a tenth of the
planning grid's smallest translational cell (:func:`pfplan.part_schema.default_fillet_tolerance`).

Units: metres, shape frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pfplan.meshes import distance_to_triangles

#: the planes a fillet vertex is snapped onto are the adjoining ones within this many tolerances
REACH = 3.0


@dataclass(frozen=True)
class Fillet:
    """A fillet found in a mesh: merged into its sharp edge, or kept."""

    faces: int  #: narrow faces (coplanar triangle sets) it is made of
    triangles: int  #: triangles of the mesh it covers
    width: float  #: the widest of its faces (m)
    deviation: float  #: how far the sharp edge stands from the mesh (m); inf when it has none
    merged: bool  #: True: the adjoining faces were extended over it; False: kept as real geometry
    centre: tuple[float, float, float] = (0.0, 0.0, 0.0)  #: the middle of its bounding box (m), to find it
    reason: str = ""  #: why it was kept

    def describe(self) -> str:
        """One line for ``pfplan check``."""
        at = ", ".join(f"{c * 1e3:.2f}" for c in self.centre)
        what = f"{self.faces} narrow face{'s' if self.faces != 1 else ''} at [{at}] mm ({self.triangles} triangles, " \
               f"up to {self.width * 1e3:.3g} mm wide)"
        if self.merged:
            return f"fillet merged into its sharp edge: {what}, the edge stands {self.deviation * 1e3:.3g} mm off"
        return f"fillet kept as real geometry: {what}, {self.reason}"


def face_groups(vertices: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coplanar faces of a triangle mesh: per triangle its face label (t,), per face its plane (f, 4)
    as unit normal and offset ``n . x = d``, and its width (f,) in metres."""
    import trimesh
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    mesh = trimesh.Trimesh(vertices, triangles, process=False)
    adj = mesh.face_adjacency
    flat = adj[mesh.face_adjacency_angles < 1e-6]
    graph = coo_matrix((np.ones(len(flat)), (flat[:, 0], flat[:, 1])), shape=(len(triangles),) * 2)
    count, label = connected_components(graph, directed=False)
    area_n = mesh.face_normals * mesh.area_faces[:, None]
    planes = np.zeros((count, 4))
    widths = np.zeros(count)
    order = np.argsort(label, kind="stable")
    for g, tris in enumerate(np.split(order, np.flatnonzero(np.diff(label[order])) + 1)):
        n = area_n[tris].sum(axis=0)
        n /= np.linalg.norm(n)
        pts = vertices[np.unique(triangles[tris])]
        planes[g] = np.r_[n, float(np.mean(pts @ n))]
        widths[g] = _width(pts, n)
    return label, planes, widths


def _width(points: np.ndarray, normal: np.ndarray) -> float:
    """The least width of planar points (k, 3) in their plane (rotating calipers on the 2-D hull)."""
    from scipy.spatial import ConvexHull, QhullError

    if len(points) == 3:  # one triangle: its least altitude
        e = np.linalg.norm(points - np.roll(points, 1, axis=0), axis=1)
        return float(np.linalg.norm(np.cross(points[1] - points[0], points[2] - points[0])) / e.max())
    a = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    uv = np.c_[points @ a, points @ np.cross(normal, a)]
    try:
        hull = uv[ConvexHull(uv).vertices]
    except QhullError:  # collinear: a degenerate face
        return 0.0
    best = np.inf
    for i in range(len(hull)):
        e = hull[(i + 1) % len(hull)] - hull[i]
        e = np.array([-e[1], e[0]]) / np.linalg.norm(e)
        best = min(best, float(np.ptp(hull @ e)))
    return best


def sharpen(vertices: np.ndarray, triangles: np.ndarray, tolerance: float
            ) -> tuple[np.ndarray, np.ndarray, tuple[Fillet, ...]]:
    """The mesh with its fillets merged into sharp edges (module docstring), and what was done.

    Parameters
    ----------
    vertices, triangles : (k, 3) metres and (t, 3) indices of a watertight mesh.
    tolerance : the narrow-face width and the largest deviation allowed (m); 0 leaves the mesh as it is.

    Returns
    -------
    The new vertices and triangles (the inputs themselves when no fillet was merged) and one
    :class:`Fillet` per fillet found, merged or kept, in a fixed order (by first triangle).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    if tolerance <= 0:
        return vertices, triangles, ()
    label, planes, widths = face_groups(vertices, triangles)
    narrow = widths < tolerance
    if not narrow.any():
        return vertices, triangles, ()
    import trimesh

    adj = trimesh.Trimesh(vertices, triangles, process=False).face_adjacency
    g0, g1 = label[adj[:, 0]], label[adj[:, 1]]
    both = narrow[g0] & narrow[g1] & (g0 != g1)
    graph = coo_matrix((np.ones(both.sum()), (g0[both], g1[both])), shape=(len(planes),) * 2)
    _, fillet_of = connected_components(graph, directed=False)
    size = float(np.ptp(vertices))
    new = vertices.copy()
    merged_mesh = None
    out: list[Fillet] = []
    firsts = sorted({int(fillet_of[label[t]]) for t in range(len(triangles)) if narrow[label[t]]},
                    key=lambda f: int(np.flatnonzero(fillet_of[label] == f)[0]))
    for f in firsts:
        groups = np.flatnonzero((fillet_of == f) & narrow)
        tris = np.flatnonzero(np.isin(label, groups))
        pts = vertices[triangles[tris]].reshape(-1, 3)
        info = dict(faces=len(groups), triangles=len(tris), width=float(widths[groups].max()),
                    centre=tuple(float(c) for c in (pts.min(axis=0) + pts.max(axis=0)) / 2))
        trial = _snap(new, vertices, triangles, label, planes, narrow, tris, tolerance, size)
        if isinstance(trial, str):
            out.append(Fillet(deviation=np.inf, merged=False, reason=trial, **info))
            continue
        # the fillet's triangles before (on the rounded surface) and after (collapsed onto the sharp edge)
        dev = max(_distance(_probes(vertices[triangles[tris]]), trial[triangles], tolerance),
                  _distance(_probes(trial[triangles[tris]]), vertices[triangles], tolerance))
        if dev > tolerance:
            out.append(Fillet(deviation=dev, merged=False, reason=f"its sharp edge would stand {dev * 1e3:.3g} mm "
                              f"off, more than the tolerance {tolerance * 1e3:.3g} mm", **info))
            continue
        mesh = _collapse(trial, triangles, size)
        if mesh is None:
            out.append(Fillet(deviation=dev, merged=False, reason="the sharpened mesh would not be watertight", **info))
            continue
        new, merged_mesh = trial, mesh
        out.append(Fillet(deviation=dev, merged=True, **info))
    if merged_mesh is None:
        return vertices, triangles, tuple(out)
    return _snap_to_file(merged_mesh[0], vertices, size), merged_mesh[1], tuple(out)


def _snap_to_file(V: np.ndarray, original: np.ndarray, size: float) -> np.ndarray:
    """Each coordinate within ``1e-9 size`` of a value the file's vertices have on that axis set to it
    exactly: a sharp corner computed from planes lands on the last bit of the sharp part's (on a CAD
    part's axis-aligned faces), so a filleted part below the tolerance gives the sharp one's pieces bit
    for bit, and the plan's ties fall alike."""
    out = V.copy()
    for k in range(3):
        values = np.unique(original[:, k])
        i = np.searchsorted(values, V[:, k]).clip(1, len(values) - 1)
        lo, hi = values[i - 1], values[i]
        nearest = np.where(np.abs(lo - V[:, k]) <= np.abs(hi - V[:, k]), lo, hi)
        close = np.abs(nearest - V[:, k]) <= 1e-9 * size
        out[close, k] = nearest[close]
    return out


#: barycentric coordinates of the points measured on each triangle: corners, edge midpoints, centroid
_BARY = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [.5, .5, 0], [0, .5, .5], [.5, 0, .5], [1 / 3, 1 / 3, 1 / 3]])


def _probes(tris: np.ndarray) -> np.ndarray:
    """Points on triangles (t, 3, 3): (7 t, 3)."""
    return np.einsum("pk,tkc->tpc", _BARY, tris).reshape(-1, 3)


def _distance(points: np.ndarray, tris: np.ndarray, tolerance: float) -> float:
    """Largest distance (m) from the points to the triangles. Points go in spatial chunks, each asking
    only the triangles near its box (within ``REACH * tolerance``: a farther triangle cannot be the
    nearest when a nearer one is within it, and a larger answer is refused anyway)."""
    points = np.unique(points.round(12), axis=0)
    cell = np.floor(points / (10 * REACH * tolerance))  # chunks compact in x and y: few triangles near each
    order = np.lexsort((points[:, 2], cell[:, 1], cell[:, 0]))
    worst = 0.0
    lo_t, hi_t = tris.min(axis=1), tris.max(axis=1)
    for s in range(0, len(points), 64):
        chunk = points[order[s:s + 64]]
        lo, hi = chunk.min(axis=0) - REACH * tolerance, chunk.max(axis=0) + REACH * tolerance
        near = np.all((hi_t >= lo) & (lo_t <= hi), axis=1)
        if not near.any():
            return np.inf
        worst = max(worst, float(distance_to_triangles(chunk, tris[near]).max()))
    return worst


def _snap(current, V0, T0, label, planes, narrow, tris, tolerance, size):
    """The vertices with one fillet's (triangles ``tris``) moved onto its adjoining planes, or why not."""
    ids = np.unique(T0[tris])
    touching = np.isin(T0, ids).any(axis=1)  # adjoining wide faces: a triangle using a fillet vertex
    wide = np.unique(label[touching])
    wide = wide[~narrow[wide]]
    P = planes[wide]
    new = current.copy()
    for i in ids:
        on = P[np.abs(P[:, :3] @ V0[i] - P[:, 3]) <= REACH * tolerance]
        if len(on) < 2:
            return f"it rounds its edge over more than {REACH:g} x the tolerance {tolerance * 1e3:.3g} mm"
        if np.linalg.matrix_rank(on[:, :3], tol=1e-3) < 2:
            return "its adjoining faces do not meet in an edge (a narrow step between parallel faces?)"
        new[i] = V0[i] - np.linalg.pinv(on[:, :3], rcond=1e-3) @ (on[:, :3] @ V0[i] - on[:, 3])
    for g, p in zip(wide, P):  # the extended faces stay planar
        members = np.unique(T0[label == g])
        if np.abs(new[members] @ p[:3] - p[3]).max() > 1e-9 * size:
            return "its adjoining faces do not meet in one sharp edge"
    return new


def _collapse(V: np.ndarray, T: np.ndarray, size: float) -> tuple[np.ndarray, np.ndarray] | None:
    """Coincident vertices merged, collapsed triangles dropped; ``None`` if the result is not watertight."""
    import trimesh
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    pairs = cKDTree(V).query_pairs(1e-9 * size, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(V),) * 2)
    _, rep = connected_components(graph, directed=False)
    first = np.full(rep.max() + 1, -1)
    for i in range(len(V) - 1, -1, -1):
        first[rep[i]] = i
    F = first[rep][T]
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    area2 = np.linalg.norm(np.cross(B - A, C - A), axis=1)
    F = F[(F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 0] != F[:, 2]) & (area2 > (1e-9 * size) ** 2)]
    used, F = np.unique(F, return_inverse=True)
    F = F.reshape(-1, 3)
    mesh = trimesh.Trimesh(V[used], F, process=False)
    if not (mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0):
        return None
    return V[used], F
