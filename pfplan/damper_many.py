"""The friction damper of one contact for many directions at once (DESIGN.md §4; issue 8), on the widened cone
(:func:`widened_damper_many`) and on the exact one (:func:`exact_damper_many`, several contacts mode by mode:
:func:`exact_damper_table`).

:func:`pfplan.friction.friction_damper`'s exact mode (one generalized tangent a contact: a planar contact
under a turn) solves each direction on its own, trying every mode of the contact; the transition rules ask it
of every candidate direction (2,578 in three dofs) for each hypothesis at each SP. For one contact the modes
are a 2x2 system or a scalar each, solved here in closed form for all the directions at once, with the same
law and the same choice (the stick test first, then the consistent mode of least reaction).
"""

from __future__ import annotations

import itertools

import numpy as np

from pfplan.friction import CONE_TOL, REST_TOL, STICK_TOL, friction_damper, in_friction_cone, mode_system


def exact_damper_many(D: np.ndarray, normal: np.ndarray, tangent: np.ndarray, mu: float, tol: float = 1e-9):
    """:func:`friction_damper` of one contact on its exact cone (``tangents=[tangent]``, ``mu > 0``) for many
    directions at once: the same law and the same choice of mode (stick, or the consistent mode of least
    reaction among the contact point held, sliding forward and back), solved in closed form per row. Rows
    where a mode's 2x2 system is near singular (a tangent with no image, or along the normal) are left to
    :func:`friction_damper` itself.

    Returns ``V, F, active`` as :func:`pfplan.friction.widened_damper_many`.

    >>> N, T = np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 1.0])
    >>> D = np.array([[0.1, -1.0, -0.1], [0.1, -1.0, 0.0], [0.9, -0.3, 0.2], [0.0, 1.0, 0.0]])
    >>> V, F, act = exact_damper_many(D, N, T, 0.3)
    >>> rows = [friction_damper(d, N[None], 0.3, T[None]) for d in D]
    >>> bool(np.allclose(V, [r[0] for r in rows], atol=1e-12)), act.tolist() == [len(r[2]) == 1 for r in rows]
    (True, True)
    """
    D = np.asarray(D, dtype=float)
    N, T = np.asarray(normal, dtype=float), np.asarray(tangent, dtype=float)
    M = len(D)
    V, F, active = D.copy(), np.zeros_like(D), np.zeros(M, bool)
    nd, td = D @ N, D @ T
    pushed = ~(nd >= -tol)
    nn, nt, tt = float(N @ N), float(N @ T), float(T @ T)
    det = nn * tt - nt * nt
    if det <= 1e-12 * max(nn * tt, 1e-300):  # the tangent has no image apart from the normal: row by row
        for j in np.flatnonzero(pushed):
            V[j], F[j], act = friction_damper(D[j], N[None], mu, T[None], tol=tol)
            active[j] = bool(act)
        return V, F, active
    # stick: -delta in cone(N + mu T, N - mu T) (in_friction_cone: the unit force's distance to the cone)
    size = np.linalg.norm(D, axis=1)
    stick = pushed & ((size <= STICK_TOL) | _in_fan(-D / np.where(size > 0, size, 1.0)[:, None], N, T, mu))
    # the contact point held: v = delta + lam N + beta T, N . v = T . v = 0
    lam_h = -(tt * nd - nt * td) / det
    beta_h = -(nn * td - nt * nd) / det
    Vh = D + lam_h[:, None] * N + beta_h[:, None] * T
    ok_h = (lam_h >= -tol) & (np.abs(beta_h) <= mu * lam_h + tol) & (np.linalg.norm(Vh, axis=1) > REST_TOL)
    best_V, best_f = np.zeros_like(D), np.full(M, np.inf)
    have = np.zeros(M, bool)
    for ok, Vm in [(ok_h, Vh)] + [_slide(D, nd, N, T, mu, s, tol) for s in (1.0, -1.0)]:
        fm = np.linalg.norm(Vm - D, axis=1)
        take = ok & (~have | (fm < best_f - 1e-12))
        best_V[take], best_f[take] = Vm[take], fm[take]
        have |= ok
    slide = pushed & ~stick & have
    V[pushed] = 0.0  # stuck, and taken to stick where no mode is consistent
    V[slide] = best_V[slide]
    F[pushed] = V[pushed] - D[pushed]
    active[pushed] = True
    return V, F, active


def _in_fan(U: np.ndarray, N: np.ndarray, T: np.ndarray, mu: float) -> np.ndarray:
    """(M,) whether unit forces ``U`` are within :data:`CONE_TOL` of ``cone(N + mu T, N - mu T)`` (the NNLS of
    :func:`in_friction_cone`, in closed form: the nearest of the origin, either ray and the fan's plane)."""
    a, b = N + mu * T, N - mu * T
    G = np.array([[a @ a, a @ b], [a @ b, b @ b]])
    x = np.linalg.solve(G, np.stack([U @ a, U @ b]))  # (2, M) projection on the span
    best = np.linalg.norm(U, axis=1) ** 2  # the origin
    inside = (x >= 0).all(axis=0)
    P = x.T @ np.stack([a, b])
    best = np.where(inside, np.minimum(best, np.sum((U - P) ** 2, axis=1)), best)
    for r in (a, b):
        c = np.maximum(U @ r, 0.0) / float(r @ r)
        best = np.minimum(best, np.sum((U - c[:, None] * r) ** 2, axis=1))
    return np.sqrt(best) <= CONE_TOL


def _slide(D, nd, N, T, mu, s, tol):
    """(ok (M,), V (M, n)) the mode sliding with sign ``s``: ``v = delta + lam (N - mu s T)``, ``N . v = 0``."""
    g = N - mu * s * T
    den = float(N @ g)
    if abs(den) <= 1e-12:
        return np.zeros(len(D), bool), D.copy()
    lam = -nd / den
    Vm = D + lam[:, None] * g
    ok = (lam >= -tol) & (s * (Vm @ T) > tol) & (np.linalg.norm(Vm, axis=1) > REST_TOL) & (np.abs(Vm @ N) <= 1e-9)
    return ok, Vm


def exact_damper_table(D: np.ndarray, normals: np.ndarray, tangents: np.ndarray, mu: float, convex: bool = False,
                       tol: float = 1e-9):
    """:func:`friction_damper` on the exact cones (``tangents`` (m, n), ``mu > 0``) for many directions ``D`` (M, n).

    One contact is :func:`exact_damper_many`. For several, each mode of the contacts (separate, held, sliding
    forward, back) is one linear system whose matrix does not depend on the direction: its pseudo-inverse is
    taken once and the law checked for all the rows at once, as :func:`pfplan.friction._solve_mode` checks one;
    the stick test is :func:`pfplan.friction.in_friction_cone` itself, asked on the rows some mode would move.
    A convex formation slides on the contact it points least into, as :func:`friction_damper` does.

    Returns ``V, F`` (M, n) and ``active``: a list of M tuples, the contacts kept, as :func:`friction_damper`'s.
    """
    D = np.asarray(D, dtype=float)
    normals = np.asarray(normals, dtype=float).reshape(-1, D.shape[1])
    tangents = np.asarray(tangents, dtype=float).reshape(normals.shape)
    m, M = len(normals), len(D)
    if m == 1 or (convex and m > 1):
        V, F = D.copy(), np.zeros_like(D)
        active: list = [()] * M
        nd = D @ normals.T
        pick = np.zeros(M, int) if m == 1 else np.argmax(nd, axis=1)
        pressed = np.ones(M, bool) if m == 1 else ~np.any(nd >= -tol, axis=1)
        for k in range(m):
            rows = np.flatnonzero(pressed & (pick == k))
            if len(rows):
                V[rows], F[rows], act = exact_damper_many(D[rows], normals[k], tangents[k], mu, tol)
                for j, a in zip(rows, act):
                    active[j] = (k,) if a else ()
        return V, F, active
    V, F = D.copy(), np.zeros_like(D)
    active = [()] * M
    pushed = ~np.all(D @ normals.T >= -tol, axis=1)
    best_V, best_f = np.zeros_like(D), np.full(M, np.inf)
    best_act = np.full(M, -1)
    modes_list = list(itertools.product(("separate", "stick", "forward", "back"), repeat=m))
    for i, modes in enumerate(modes_list):
        ok, Vm = _mode_many(D, normals, tangents, mu, modes, tol)
        ok &= pushed
        fm = np.linalg.norm(Vm - D, axis=1)
        take = ok & ((best_act < 0) | (fm < best_f - 1e-12))
        best_V[take], best_f[take], best_act[take] = Vm[take], fm[take], i
    for j in np.flatnonzero(pushed):
        if best_act[j] >= 0 and not in_friction_cone(-D[j], normals, mu, tangents):
            V[j] = best_V[j]
            active[j] = tuple(k for k, mode in enumerate(modes_list[best_act[j]]) if mode != "separate")
        else:  # sticks (or no consistent mode: taken to stick)
            V[j] = 0.0
            active[j] = tuple(range(m))
        F[j] = V[j] - D[j]
    return V, F, active


def _mode_many(D, normals, tangents, mu, modes, tol):
    """(ok (M,), V (M, n)): :func:`pfplan.friction._solve_mode` of one mode for every row of ``D``."""
    cols, rows, kinds = mode_system(normals, tangents, mu, modes)
    if not cols:
        return np.all(D @ normals.T >= -tol, axis=1), D.copy()
    G, C = np.array(cols).T, np.array(rows)
    X = -(D @ C.T) @ np.linalg.pinv(C @ G).T  # (M, k): the least-squares solutions, as lstsq's
    V = D + X @ G.T
    ok = (np.linalg.norm(V @ C.T, axis=1) <= 1e-9) & (np.linalg.norm(V, axis=1) > REST_TOL)
    lam = {kind[1]: X[:, i] for i, kind in enumerate(kinds) if kind[0] in ("lam", "slide")}
    for i, kind in enumerate(kinds):
        k = kind[1]
        ok &= lam[k] >= -tol
        if kind[0] == "beta":
            ok &= np.abs(X[:, i]) <= mu * lam[k] + tol
        if kind[0] == "slide":
            ok &= kind[2] * (V @ tangents[k]) > tol
    for k, mode in enumerate(modes):
        if mode == "separate":
            ok &= V @ normals[k] >= -tol
    return ok, V


def widened_damper_many(D: np.ndarray, normal: np.ndarray, mu: float, tol: float = 1e-9):
    """:func:`friction_damper` of one contact (widened cone, ``mu > 0``) for many directions at once.

    Parameters
    ----------
    D : (M, n) commanded directions, scaled coordinates.
    normal : (n,) the contact's unit generalized normal.
    mu : Coulomb coefficient, > 0.

    Returns
    -------
    V, F : (M, n) motions and reactions, as :func:`friction_damper` row by row.
    active : (M,) bool, whether the contact is kept (its ``active`` is ``(0,)``, else ``()``).

    >>> D = np.array([[np.sin(0.2), -np.cos(0.2)], [np.sin(0.5), -np.cos(0.5)], [0.0, 1.0]])
    >>> V, F, act = widened_damper_many(D, np.array([0.0, 1.0]), 0.3)
    >>> rows = [friction_damper(d, np.array([[0.0, 1.0]]), 0.3) for d in D]
    >>> bool(np.allclose(V, [r[0] for r in rows], atol=1e-15)), act.tolist() == [len(r[2]) == 1 for r in rows]
    (True, True)
    """
    D = np.asarray(D, dtype=float)
    g = np.asarray(normal, dtype=float)
    lam = np.maximum(0.0, -(D @ g)) / float(g @ g)  # (M,)
    f0 = lam[:, None] * g[None, :]
    pushed = np.linalg.norm(f0, axis=1) > tol
    v0 = D + f0
    kept = np.abs(v0 @ g) <= 1e-7
    speed = np.linalg.norm(v0, axis=1)
    size = np.linalg.norm(D, axis=1)  # |-delta|
    along = -(D @ g)
    cone = (size <= STICK_TOL) | ((along > 0) & (np.sqrt(np.maximum(0.0, size ** 2 - along ** 2))
                                                 <= mu * along + STICK_TOL * size))
    stick = pushed & ((speed <= mu * lam + tol) | cone)
    slide = pushed & ~stick
    V, F = D.copy(), np.zeros_like(D)
    V[stick], F[stick] = 0.0, -D[stick]
    scale = 1.0 - mu * lam[slide] / speed[slide]
    V[slide] = v0[slide] * scale[:, None]
    F[slide] = V[slide] - D[slide]
    active = stick | (slide & kept)
    return V, F, active
