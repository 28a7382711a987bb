"""Polyhedral cones of generalized normals: angles, projections and the damper motion.

All vectors are in scaled coordinates (DESIGN.md §2). A hypothesis's normal cone is
``N_h = cone(normals)``; with friction ``mu`` it is widened by the friction angle
``atan(mu)`` (exact for one contact, a conservative widening for several). The damper here
is frictionless; :mod:`pfplan.friction` adds Coulomb friction and is this one at ``mu = 0``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import nnls as scipy_nnls

from pfplan.arrays import norm

try:  # the compiled routine scipy.optimize.nnls calls (scipy 1.15 and later)
    from scipy.optimize._slsqplib import nnls as _nnls_routine
except ImportError:  # pragma: no cover - another scipy: its public function
    _nnls_routine = None


def nnls(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
    """``scipy.optimize.nnls(A, b)``: the same compiled routine on the same arrays, so the same bits, without
    the public function's per-call checks (a deprecation wrapper, ``asarray_chkfinite``, shape checks: about
    3 us of a call that takes 2-20 us here; the cones and friction dampers make half a million a plan).
    Anything that is not finite, or not a 2-D ``A`` with a 1-D ``b`` of as many rows, goes to scipy's function
    (its errors). ``nnls(A, b)`` equals ``scipy_nnls(A, b)`` bit for bit (tests/test_fast_paths.py)."""
    A = np.asarray(A, dtype=np.float64, order="C")  # as scipy.optimize.nnls converts them
    b = np.asarray(b, dtype=np.float64)
    if (_nnls_routine is None or A.ndim != 2 or b.ndim != 1 or len(b) != len(A)
            or not math.isfinite(A.sum()) or not math.isfinite(b.sum())):  # a sum is finite only if every term is
        return scipy_nnls(A, b)
    x, rnorm, info = _nnls_routine(A, b, 3 * A.shape[1])  # scipy's default maxiter
    if info == 3:
        raise RuntimeError("Maximum number of iterations reached.")
    return x, rnorm


def project_cone(v: np.ndarray, generators: np.ndarray) -> np.ndarray:
    """Euclidean projection of ``v`` (n,) onto ``cone(generators)`` ((m, n) rows)."""
    if len(generators) == 0:
        return np.zeros_like(v)
    if len(generators) == 1:
        g = generators[0]
        return max(0.0, float(v @ g)) / float(g @ g) * g
    lam, _ = nnls(generators.T, v)
    return generators.T @ lam


def angle_to_cone(d: np.ndarray, generators: np.ndarray) -> np.ndarray:
    """Angle (rad) from each unit direction in ``d`` (k, n) to the cone; pi/2 when >= 90 deg."""
    d = np.atleast_2d(d)
    if len(generators) == 1:
        return np.arccos(np.clip(d @ generators[0], -1.0, 1.0))
    out = np.empty(len(d))
    for i, v in enumerate(d):
        p = project_cone(v, generators)
        size = norm(p)
        out[i] = np.arccos(min(1.0, size)) if size > 1e-12 else np.pi / 2
    return out


def near_cone(d: np.ndarray, generators: np.ndarray, mu_angle: float, u_phi: float) -> np.ndarray:
    """(k,) bool ``np.maximum(0.0, angle_to_cone(d, generators) - mu_angle) <= u_phi``: whether each unit
    direction of ``d`` (k, n) lies within ``mu_angle + u_phi`` of the cone (a force region,
    :func:`pfplan.force_regions.force_regions`), the NNLS of :func:`angle_to_cone` taken only where no
    certificate decides. With unit generators, ``a`` their mean direction, ``h`` the least ``a . g_j``
    and ``alpha = mu_angle + u_phi`` (below pi/2), each certificate holds by a margin of
    :data:`_NEAR_MARGIN` rad, far beyond the NNLS's rounding:

    * inside: the cone is within ``arccos(d . g_j)`` of ``d`` for every generator;
    * outside: the cone lies within ``arccos(h)`` of ``a``, so at least ``angle(d, a) - arccos(h)`` from
      ``d``; or no generator has ``d . g_j >= 0`` (the projection is 0, the angle pi/2);
    * outside: the residual ``r = e - p`` of a direction ``e`` already projected, ``w = r / |r|``, with
      ``eps`` the largest ``g_j . w`` (0 up to rounding), bounds the distance from ``d`` to the cone by
      ``d . w - eps / h`` (the coefficients of the nearest point sum to at most ``1 / h``); the distance
      is the angle's sine.

    Otherwise the NNLS decides, as in :func:`angle_to_cone`; so for every cone and direction not of unit
    rows (within :data:`_UNIT`: the candidate directions are unit to 2e-12; the angle :func:`angle_to_cone`
    takes, ``arccos |p|``, then moves by less than 1e-8 rad, far less than the margin, with ``alpha``
    between 1e-3 and pi/2 - 1e-3, else the NNLS for all).
    The same answers as the NNLS for every direction (tests/test_fast_paths.py)."""
    d = np.atleast_2d(d)
    G = np.asarray(generators, dtype=float)
    alpha = mu_angle + u_phi
    slow = len(G) < 2 or not 1e-3 < alpha < np.pi / 2 - 1e-3 or not (
        np.all(np.abs(np.einsum("ij,ij->i", G, G) - 1.0) <= _UNIT)
        and np.all(np.abs(np.einsum("ij,ij->i", d, d) - 1.0) <= _UNIT))
    if slow:
        return np.maximum(0.0, angle_to_cone(d, G) - mu_angle) <= u_phi
    S = d @ G.T
    best = S.max(axis=1)
    out = np.arccos(np.clip(best, -1.0, 1.0)) < alpha - _NEAR_MARGIN
    decided = out | (best < -1e-12)
    axis = G.sum(axis=0)
    size = float(np.linalg.norm(axis))
    h = float((G @ axis).min()) / size if size > 0 else 0.0
    if h > 1e-3:  # pointed: the mean direction's bound, and the residuals' below
        half = float(np.arccos(min(1.0, h)))
        decided |= np.arccos(np.clip(d @ (axis / size), -1.0, 1.0)) - half > alpha + _NEAR_MARGIN
    sin_alpha = float(np.sin(alpha))
    W: list = []  # unit residuals of the directions projected so far
    slack: list = []  # their eps / h
    rows, angles = [], []
    for i in np.flatnonzero(~decided):
        v = d[i]
        if W and float((np.array(W) @ v - slack).max()) > sin_alpha + _NEAR_MARGIN:
            continue  # outside
        p = project_cone(v, G)
        size = norm(p)
        rows.append(i)
        angles.append(np.arccos(min(1.0, size)) if size > 1e-12 else np.pi / 2)  # as angle_to_cone
        r = v - p
        size = norm(r)
        if h > 1e-3 and size > 1e-9:
            w = r / size
            W.append(w)
            slack.append(max(0.0, float((G @ w).max())) / h)
    if rows:
        out[rows] = np.maximum(0.0, np.array(angles) - mu_angle) <= u_phi
    return out


#: :func:`near_cone`: how far (rad; the sine for the residuals' bound) a certificate must clear the threshold
_NEAR_MARGIN = 1e-6
#: :func:`near_cone` takes its certificates where every row is unit within this
_UNIT = 1e-9


def cone_shape(generators: np.ndarray) -> tuple:
    """What :func:`near_cone_one` takes of a cone, found once per cone: whether every row is unit within ``_UNIT``
    (:func:`near_cone`'s condition for its certificates), and for a pointed cone (``h > 1e-3``, as in
    :func:`near_cone`) its unit mean direction ``a`` and ``arccos h``, ``h`` the least ``a . g_j`` (else None)."""
    G = np.asarray(generators, dtype=float)
    unit = bool(len(G) >= 2 and np.all(np.abs(np.einsum("ij,ij->i", G, G) - 1.0) <= _UNIT))
    axis = G.sum(axis=0)
    size = float(np.linalg.norm(axis))
    h = float((G @ axis).min()) / size if unit and size > 0 else 0.0
    return (unit, axis / size, float(np.arccos(min(1.0, h)))) if h > 1e-3 else (unit, None, 0.0)


def near_cone_one(d: np.ndarray, generators: np.ndarray, mu_angle: float, u_phi: float, shape: tuple) -> bool:
    """``max(0.0, angle_to_cone(d[None], generators)[0] - mu_angle) <= u_phi`` for one direction ``d`` (n,), the
    NNLS taken only where none of :func:`near_cone`'s first three certificates decides (the run-time force label
    of six dofs asks one reading against every cone of an SP, of up to 160 generators): with unit rows and a unit
    ``d`` (``shape``: :func:`cone_shape`), a generator within ``alpha - _NEAR_MARGIN`` of ``d`` (inside); none with
    ``d . g_j >= -1e-12`` (the projection is 0, the angle pi/2: outside); or, the cone pointed, ``d`` more than
    ``alpha + _NEAR_MARGIN`` beyond the cone's bound about its mean direction (outside). The same answers as the
    NNLS (tests/test_fast_numerics.py)."""
    G = generators
    alpha = mu_angle + u_phi
    unit, axis, half = shape
    if unit and 1e-3 < alpha < np.pi / 2 - 1e-3 and abs(float(d @ d) - 1.0) <= _UNIT:
        best = float((G @ d).max())
        if best < -1e-12:
            return False
        if math.acos(min(1.0, best)) < alpha - _NEAR_MARGIN:
            return True
        if axis is not None and math.acos(max(-1.0, min(1.0, float(d @ axis)))) - half > alpha + _NEAR_MARGIN:
            return False
    return max(0.0, float(angle_to_cone(d[None], G)[0]) - mu_angle) <= u_phi


def angle_to_cone_all(d: np.ndarray, generators: np.ndarray, tol: float = 1e-12,
                      subsets: dict | None = None) -> np.ndarray:
    """:func:`angle_to_cone` for many directions at once, by the cone's faces.

    The projection of a direction onto ``cone(G)`` is its projection onto the span of some
    subset of generators with non-negative coefficients, the one nearest to it; for unit
    ``d`` that is the feasible subset projection of largest norm, and the angle is
    ``arccos`` of that norm. Every subset of up to ``n`` generators is tried, vectorised
    over ``d``: meant for the few generators of one hypothesis's cone. Equal to
    :func:`angle_to_cone` up to rounding. ``subsets``, a dict the caller keeps for one ``d`` and
    ``tol``, holds each subset's feasible directions and their squared norms (cones of neighbouring
    SPs share generators): the same values, computed once.
    """
    from itertools import combinations

    d = np.atleast_2d(d)
    G = np.atleast_2d(np.asarray(generators, dtype=float))
    best = np.zeros(len(d))  # the empty subset: projection 0
    for k in range(1, min(len(G), d.shape[1]) + 1):
        for subset in combinations(range(len(G)), k):
            S = G[list(subset)]
            key = S.tobytes() if subsets is not None else None
            if key is not None and key in subsets:
                found = subsets[key]
            else:
                found = _subset_projection(d, S, k, tol)
                if key is not None:
                    subsets[key] = found
            if found is not None:
                rows, p2 = found  # best = where(ok & (p2 > best), p2, best) on the feasible rows
                best[rows] = np.where(p2 > best[rows], p2, best[rows])
    return np.arccos(np.clip(np.sqrt(best), 0.0, 1.0))


def _subset_projection(d: np.ndarray, S: np.ndarray, k: int, tol: float):
    """For :func:`angle_to_cone_all`: the directions (rows of ``d``) whose projection on the span of the
    ``k`` generators ``S`` has non-negative coefficients, and its squared norm there; ``None`` when
    ``S`` is degenerate."""
    gram = S @ S.T
    if np.linalg.matrix_rank(gram) < k:
        return None
    c = np.linalg.solve(gram, S @ d.T).T  # (k-dim coefficients per direction)
    ok = np.all(c >= -tol, axis=1)
    p2 = np.einsum("ij,ij->i", c, d @ S.T)  # |p|^2 = c . (S d)
    rows = np.flatnonzero(ok)
    return rows, p2[rows]


def damper(delta: np.ndarray, normals: np.ndarray, convex: bool = False, tol: float = 1e-9):
    """Frictionless generalized damper: motion and reaction for a commanded direction.

    ``v = argmin |v - delta|`` subject to ``N_k . v >= 0`` for all contacts (a concave
    formation or a single contact), or for at least one contact (a convex formation,
    whose free side is the union of half-spaces).

    Returns
    -------
    v : (n,) the motion.
    f : (n,) the reaction force, ``v - delta`` (in the normal cone).
    active : tuple of contact indices with ``N_k . v = 0`` that carry force.
    """
    delta = np.asarray(delta, dtype=float)
    if len(normals) == 0:
        return delta.copy(), np.zeros_like(delta), ()
    if convex and len(normals) > 1:
        if np.any(normals @ delta >= -tol):
            return delta.copy(), np.zeros_like(delta), ()
        k = int(np.argmax(normals @ delta))  # the surface it slides off onto
        f = -(normals[k] @ delta) * normals[k]
        return delta + f, f, (k,)
    f = project_cone(-delta, normals)
    v = delta + f
    if np.linalg.norm(f) <= tol:
        return delta.copy(), np.zeros_like(delta), ()
    active = tuple(int(k) for k in np.flatnonzero(np.abs(normals @ v) <= 1e-7))
    return v, f, active
