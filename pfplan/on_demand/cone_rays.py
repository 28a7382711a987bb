"""The extreme rays of a finitely generated cone: the generators none of the others' cone holds.

The six-dof partition reduces each (SP, hypothesis) cone, up to 48 contacts' normals at 64 box corners,
to its extreme rays (:meth:`pfplan.on_demand.six_dof_space.SixDofContactSpace.normals_over`).
:func:`extreme_rays_by_nnls` is the definition, one NNLS per row; :func:`extreme_rays` gives the same
rows, most of them decided by certificates that cannot disagree with it.
"""

from __future__ import annotations

import numpy as np

from pfplan.arrays import norm
from pfplan.cones import project_cone


def extreme_rays(G: np.ndarray, tol: float = 1e-6) -> np.ndarray:
    """The rows of ``G`` (k, n) that are not in the cone of the others (the same cone, fewer generators).

    Row by row in order, a row within ``tol`` of the cone of the rows still kept (and not yet asked) is
    dropped: :func:`extreme_rays_by_nnls`, one NNLS over all the other rows per row. This is the same
    answer, row for row, with most rows decided by certificates that cannot disagree with it
    (:func:`_decide_row`); where none applies, that NNLS is taken.

    >>> extreme_rays(np.array([[1.0, 0.0], [0.0, 1.0], [0.6, 0.8]])).tolist()
    [[1.0, 0.0], [0.0, 1.0]]
    """
    k = len(G)
    if k < _FEW_ROWS:
        return extreme_rays_by_nnls(G, tol)
    axis = G.sum(axis=0)
    axis /= np.linalg.norm(axis)
    height = G @ axis
    if height.min() <= _POINTED:  # not clearly pointed: no bound on the cone's coefficients
        return extreme_rays_by_nnls(G, tol)
    vertex = _certified_vertices(G, axis, height, tol)
    lam = 1.0 / height.min()  # the coefficients of a point of the cone of norm <= 1 sum to at most this
    keep = np.ones(k, bool)
    index = np.arange(k)
    for i in range(k):
        if vertex[i]:
            continue
        others = index[keep & (index != i)]
        verdict = _decide_row(G, i, others, vertex, lam, tol)
        if verdict is None:  # no certificate: the slow test itself
            verdict = not (len(others) and norm(project_cone(G[i], G[others]) - G[i]) <= tol)
        keep[i] = verdict
    return G[keep]


#: below this many rows :func:`extreme_rays` is :func:`extreme_rays_by_nnls`
_FEW_ROWS = 8
#: the rows' least component along their mean direction for the certificates (else the slow test)
_POINTED = 1e-3
#: linear functionals tried on the rows for :func:`_certified_vertices` (a fixed draw: it decides only
#: which rows are certified at once, never what is kept)
_FUNCTIONALS = np.random.default_rng(0).normal(size=(512, 6))
#: column-generation rounds of :func:`_decide_row`, and columns added per round
_ROUNDS, _ADDED = 3, 8


def extreme_rays_by_nnls(G: np.ndarray, tol: float = 1e-6) -> np.ndarray:
    """:func:`extreme_rays` by one NNLS per row over all the others (the reference; slow for many rows).

    >>> extreme_rays_by_nnls(np.array([[1.0, 0.0], [0.0, 1.0], [0.6, 0.8]])).tolist()
    [[1.0, 0.0], [0.0, 1.0]]
    """
    keep = np.ones(len(G), bool)
    for i in range(len(G)):
        others = G[keep & (np.arange(len(G)) != i)]
        if len(others) and norm(project_cone(G[i], others) - G[i]) <= tol:
            keep[i] = False
    return G[keep]


def _certified_vertices(G: np.ndarray, axis: np.ndarray, height: np.ndarray, tol: float) -> np.ndarray:
    """(k,) bool: rows certainly more than ``2 tol`` from the cone of all the other rows, so that the slow
    test keeps them whatever it dropped before. The rows scaled to ``height`` 1 are points of a
    hyperplane; a point that maximises a linear functional ``a`` by a margin ``m`` over every other is
    separated from them by ``w = a - (a . p_i - m / 2) axis`` (``w . g_j <= 0 < w . g_i``), so its
    distance to their cone is at least ``w . g_i / |w|``."""
    P = G / height[:, None]
    A = np.vstack([P - P.mean(axis=0), _FUNCTIONALS[:, :G.shape[1]]]) if G.shape[1] <= 6 else P - P.mean(axis=0)
    S = A @ P.T
    rows = np.arange(len(A))
    best = S.argmax(axis=1)
    top = S[rows, best]
    S[rows, best] = -np.inf
    margin = top - S.max(axis=1)
    W = A - (top - margin / 2)[:, None] * axis[None]
    bound = height[best] * (margin / 2) / np.linalg.norm(W, axis=1)
    out = np.zeros(len(G), bool)
    out[best[bound > 2 * tol]] = True
    return out


def _decide_row(G: np.ndarray, i: int, others: np.ndarray, vertex: np.ndarray, lam: float, tol: float):
    """Whether :func:`extreme_rays_by_nnls` keeps row ``i`` given the rows ``others`` still kept, when a
    certificate says so, else None. The row is projected on the cone of a subset of ``others`` (the
    certified rows, then those its residual ``r`` points towards most): within ``tol / 1000`` it is
    within ``tol`` of the larger cone too (dropped); if no other row has ``g_j . r`` above ``eps``, the
    distance to the whole cone is at least ``sqrt(|r|^2 - 2 |r . p| - 2 eps lam)``, and above ``2 tol``
    it is kept (``lam`` bounds the coefficients of the projection)."""
    g = G[i]
    sub = np.flatnonzero(vertex)
    for _ in range(_ROUNDS):
        p = project_cone(g, G[sub])
        r = g - p
        d2 = float(r @ r)
        if d2 <= (1e-3 * tol) ** 2:
            return False
        along = G[others] @ r
        eps = max(float(along.max()), 0.0) if len(others) else 0.0
        if d2 - 2.0 * abs(float(r @ p)) - 2.0 * eps * lam > (2.0 * tol) ** 2:
            vertex[i] = True
            return True
        add = others[np.argpartition(-along, _ADDED)[:_ADDED]] if len(others) > _ADDED else others
        sub = np.union1d(sub, add)
    return None
