"""The generalized damper with Coulomb friction (DESIGN.md §4): stick, or slide on the cone.

Scaled coordinates throughout (DESIGN.md §2). Under damping control the part moves at
``v = delta + f`` (speed and admittance 1): the controller pushes with ``delta - v`` and the
contacts answer with the generalized reaction ``f``; quasi-statically the two balance.

**Contacts.** Contact ``k`` at world point ``p_k`` with world normal ``n_k`` (out of the
environment) and world tangents ``t_ki`` carries the world force ``c_k = a_k n_k + sum_i b_ki t_ki``
with Coulomb's law ``|b_k| <= mu a_k``. Its generalized images (:func:`contact_generators`)
are ``N_k = S^-1 J_k^T n_k / nu_k`` (unit) and ``T_ki = S^-1 J_k^T t_ki / nu_k``, with
``nu_k = |S^-1 J_k^T n_k|`` and ``S`` the dof scales, so the contact's generalized force is
``lam_k N_k + T_k beta_k`` (``lam_k = nu_k a_k``, ``beta_k = nu_k b_k``, still
``|beta_k| <= mu lam_k``) and, by duality, ``N_k . v`` and ``T_k^T v`` are the normal and the
slip velocities of the contact point over ``nu_k``. The *friction cone* of a hypothesis is
``FC = sum_k {lam N_k + T_k beta : |beta| <= mu lam}``.

**The law.** For each contact: ``N_k . v >= 0``, ``lam_k >= 0``, ``lam_k (N_k . v) = 0``; when
its slip ``u_k = T_k^T v`` is non-zero, ``beta_k = -mu lam_k u_k / |u_k|`` (on the cone's
boundary, opposing the slip), else ``|beta_k| <= mu lam_k``.

* **Stick** (``v = 0``, jamming or wedging) when ``-delta`` lies in ``FC``: then ``f = -delta``.
* **Slide** otherwise. For one contact of tangent ``T`` (one tangent, a planar contact), the
  contact kept and slipping with sign ``s = sign(T . v)``:
  ``v = delta + lam (N - mu s T)``; ``N . v = 0`` gives ``lam = -N.delta / (1 - mu s N.T)``, and the
  solution holds when ``lam >= 0`` and ``s T . v > 0``. With translations only ``N . T = 0`` and
  ``|T| = 1``: ``lam = -N.delta`` as without friction, the motion keeps the frictionless
  direction ``delta_t = delta + lam N`` and its length drops by ``mu lam``:
  ``v = delta_t (1 - mu lam / |delta_t|)``, sliding exactly when ``|delta_t| > mu lam``, i.e. when
  ``-delta`` is more than ``atan(mu)`` from ``N``.

**Two models of the cone.**

* *Widened* (``tangents=None``): only the generalized normals are known, and the tangents of
  contact ``k`` are taken as all of ``N_k``'s orthogonal complement, ``T_k T_k^T = I - N_k N_k^T``:
  the cone of half-angle ``atan(mu)`` about ``N_k``. It is exact for translational dofs (the
  contact point moves with the part, ``J = I``; a contact of a planar task, whose z tangent
  maps to zero, included). Every kept contact then slips with the part's own velocity, so a
  kept contact sticks only when the part stops, and the sliding solution is the frictionless
  one shortened: with ``lam`` the frictionless normal forces, ``Lam = sum_k lam_k`` and
  ``v_0 = delta + sum_k lam_k N_k`` the frictionless motion, ``v = v_0 (1 - mu Lam / |v_0|)`` and
  ``f_k = lam_k (N_k - mu v_0 / |v_0|)``, which satisfies the law above contact by contact
  (``v_0`` is tangent to the kept contacts, the others keep ``N . v >= 0`` when ``v_0`` is scaled
  down). When ``|v_0| <= mu Lam``, ``-delta = sum_k lam_k (N_k - v_0 / Lam)`` lies in ``FC``.
* *Exact* (``tangents`` given, one generalized tangent per contact: planar contacts with a
  rotational dof, where ``N . T != 0`` and ``|T| != 1``, but ``T`` not along ``N``): stick when ``-delta`` is a non-negative
  combination of the generators ``N_k +- mu T_k``; otherwise every mode of the contacts
  (separate, stick, slide forward, slide back) is solved as a linear system and checked
  against the law, and of the consistent motions the one with the least reaction is taken
  (Gauss's least constraint; without friction it is the frictionless damper's). When no
  mode is consistent (a Painlevé-like case) the part is taken to stick.

A command that pushes into no contact (``N_k . delta >= 0`` for all ``k``) moves the part
freely, ``v = delta``, even where ``-delta`` lies in ``FC``: the rigid contacts could hold it only
with internal forces (a wedge's preload), which nothing here supplies. Otherwise ``FC`` is
the sum of all the contacts' cones, internal forces included: where two cones face each
other (two contacts whose segment lies inside both, Whitney's wedging) it may hold every
push, and the damper takes that as sticking, as the conservative reading for jamming.

A convex formation (the free side a union of half-spaces) is left when ``delta`` points to
the free side of any of its contacts, and otherwise slides on the contact it points least
into, as :func:`pfplan.cones.damper` does, now with that contact's friction.

With ``mu = 0`` every function here is :func:`pfplan.cones.damper`'s answer, bit for bit.
"""

from __future__ import annotations

import functools
import itertools

import numpy as np

from pfplan.arrays import norm
from pfplan.cones import damper, nnls
from pfplan.kinematics import point_jacobian

#: the reaction is taken to lie in the friction cone when NNLS leaves a residual below this
STICK_TOL = 1e-9
#: below this |v| (scaled, per unit command) the part is taken not to move
REST_TOL = 1e-9


def contact_generators(dofs: tuple[str, ...], scales: np.ndarray, q: np.ndarray, p_W: np.ndarray,
                       n_W: np.ndarray, t_W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Generalized unit normal ``N`` and tangent ``T`` (scaled, (n,) each) of a world contact.

    Parameters
    ----------
    dofs, scales : the task's dof names and their factors to scaled coordinates (DESIGN.md §2).
    q : (n,) configuration, dof units.
    p_W : (3,) contact point, world frame (m).
    n_W : (3,) unit normal out of the environment, onto the moving part.
    t_W : (3,) unit tangent, orthogonal to ``n_W``.

    Returns
    -------
    ``N = S^-1 J^T n_W / nu`` and ``T = S^-1 J^T t_W / nu``, ``nu = |S^-1 J^T n_W|`` (module docstring).

    >>> N, T = contact_generators(("x", "y", "rz"), np.array([1.0, 1.0, 0.5]), np.zeros(3),
    ...                           np.array([0.5, 0.0, 0.0]), np.array([-1.0, 0, 0]), np.array([0, 1.0, 0]))
    >>> N.round(6).tolist(), T.round(6).tolist()
    ([-1.0, 0.0, 0.0], [0.0, 1.0, 1.0])
    """
    J = point_jacobian(dofs, q, p_W)
    n_gen = J.T @ np.asarray(n_W, float) / scales
    nu = float(np.linalg.norm(n_gen))
    if nu <= 1e-12:
        raise ValueError("the contact normal does not act on the task's dofs")
    return n_gen / nu, J.T @ np.asarray(t_W, float) / scales / nu


def widened_tangents(normal: np.ndarray) -> np.ndarray:
    """(n-1, n) orthonormal basis of the complement of a unit ``normal`` (the widened model)."""
    n = len(normal)
    _, _, vt = np.linalg.svd(np.asarray(normal, float).reshape(1, n))
    return vt[1:]


def _cone_generators(normals: np.ndarray, mu: float, tangents) -> np.ndarray:
    """Rays of the friction cone: ``N +- mu T`` (exact, and widened in 2 dof), or for the widened
    cone in n >= 3 dof ``N + mu u`` for ``u`` on a polygon (n = 3, 32 sides) or the +-axes and
    +-diagonals of the complement: an inner approximation of the round cone."""
    rays = []
    for k, N in enumerate(normals):
        if tangents is not None:
            T = np.atleast_2d(tangents[k])
        else:
            B = widened_tangents(N)
            if len(B) == 1:
                T = B
            elif len(B) == 2:
                a = np.linspace(0.0, np.pi, 16, endpoint=False)
                T = np.cos(a)[:, None] * B[0] + np.sin(a)[:, None] * B[1]
            else:
                T = np.vstack([B] + [(B[i] + s * B[j]) / np.sqrt(2) for i in range(len(B))
                                     for j in range(i + 1, len(B)) for s in (1.0, -1.0)])
        rays.extend([N + mu * T, N - mu * T])
    return np.vstack(rays)


@functools.lru_cache(maxsize=4096)
def _cached_generators(normals: bytes, n: int, mu: float, tangents: bytes | None) -> np.ndarray:
    """:func:`_cone_generators` of normals and tangents given as bytes: a damper asked for many
    directions against the same contacts builds their cone once."""
    N = np.frombuffer(normals, dtype=float).reshape(-1, n)
    T = None if tangents is None else np.frombuffer(tangents, dtype=float).reshape(len(N), -1, n)
    rays = _cone_generators(N, mu, T)
    rays.setflags(write=False)
    return rays


def in_friction_cone(force: np.ndarray, normals: np.ndarray, mu: float, tangents=None) -> bool:
    """Whether ``force`` (n,) lies in the friction cone of the contacts (module docstring).

    One widened contact is decided exactly, by the angle to its normal; otherwise by NNLS on
    the cone's rays (:func:`_cone_generators`).

    >>> bool(in_friction_cone(np.array([0.2, 1.0]), np.array([[0.0, 1.0]]), 0.3))
    True
    >>> bool(in_friction_cone(np.array([0.4, 1.0]), np.array([[0.0, 1.0]]), 0.3))
    False
    """
    force = np.asarray(force, float)
    size = norm(force)
    if size <= STICK_TOL:
        return True
    if len(normals) == 0:
        return False
    if tangents is None and len(normals) == 1:
        along = float(normals[0] @ force)
        return along > 0 and np.sqrt(max(0.0, size ** 2 - along ** 2)) <= mu * along + STICK_TOL * size
    rays, lam = _cached_cone(np.ascontiguousarray(normals, float).tobytes(), len(force), mu,
                             None if tangents is None else np.ascontiguousarray(tangents, float).tobytes())
    unit = force / size
    if len(rays) > _FEW_RAYS:
        verdict = _cone_certificate(rays, lam, unit)
        if verdict is not None:
            return verdict
    _, res = nnls(rays.T, unit)
    return res <= CONE_TOL


#: :func:`in_friction_cone`: a unit force whose NNLS residual on the cone's rays is at most this is inside
CONE_TOL = 1e-7
#: cones of more rays than this are first asked of :func:`_cone_certificate` (six dofs: 50 rays a contact)
_FEW_RAYS = 96
#: :func:`_cone_certificate`: rays of the first subset, rounds, and rays added per round
_FIRST, _ROUNDS, _ADDED = 24, 4, 12
#: a cone with no bound on its coefficients (its rays not all on one side of their mean direction) is
#: certified outside when no ray has ``ray . r`` above this (rounding) and ``f`` is this many
#: :data:`CONE_TOL` away (where the certificate takes ``eps`` as 0: no bound ``lam`` to weigh it by)
_KKT, _FAR = 1e-12, 100.0


@functools.lru_cache(maxsize=4096)
def _cached_cone(normals: bytes, n: int, mu: float, tangents: bytes | None) -> tuple[np.ndarray, float]:
    """The rays of :func:`_cached_generators` and a bound on the sum of the coefficients of a point of
    their cone of norm at most 1 (``1 / min_j ray_j . c`` for ``c`` their mean direction; infinite
    when some ray is not clearly on its positive side)."""
    rays = _cached_generators(normals, n, mu, tangents)
    c = rays.sum(axis=0)
    size = np.linalg.norm(c)
    least = float((rays @ (c / size)).min()) if size > 0 else 0.0
    return rays, (1.0 / least if least > 1e-6 else float(np.inf))


def _cone_certificate(rays: np.ndarray, lam: float, f: np.ndarray) -> bool | None:
    """Whether the unit force ``f`` is within :data:`CONE_TOL` of ``cone(rays)`` as one NNLS over all the
    rays says, when a certificate shows it, else None (then that NNLS decides).

    ``f`` is projected on the cone of a subset of the rays (those nearest it, then those its residual
    ``r`` points towards most). Within ``CONE_TOL / 2`` of the smaller cone it is within ``CONE_TOL`` of
    the whole one (inside). If no ray has ``ray . r`` above ``eps``, the distance to the whole cone is at
    least ``sqrt(|r|^2 - 2 |r . p| - 2 eps lam)`` (``p`` the projection, ``lam`` the bound of
    :func:`_cached_cone`); above ``2 CONE_TOL`` it is outside."""
    sub = np.argpartition(-(rays @ f), _FIRST)[:_FIRST]
    for _ in range(_ROUNDS):
        S = rays[sub]
        x, _ = nnls(S.T, f)
        p = S.T @ x
        r = f - p
        d2 = float(r @ r)
        if d2 <= (0.5 * CONE_TOL) ** 2:
            return True
        along = rays @ r
        eps = max(float(along.max()), 0.0)
        if lam < np.inf:
            if d2 - 2.0 * abs(float(r @ p)) - 2.0 * eps * lam > (2.0 * CONE_TOL) ** 2:
                return False
        elif eps <= _KKT and d2 - 2.0 * abs(float(r @ p)) > (_FAR * CONE_TOL) ** 2:
            return False  # p is the projection on the whole cone up to rounding (its optimality conditions)
        sub = np.union1d(sub, np.argpartition(-along, _ADDED)[:_ADDED])
    return None


def sticks(delta: np.ndarray, normals: np.ndarray, mu: float, tangents=None, convex: bool = False) -> bool:
    """Whether the commanded ``delta`` leaves the part at rest: :func:`friction_damper` gives ``v = 0``."""
    v, _, _ = friction_damper(delta, normals, mu, tangents, convex)
    return bool(np.linalg.norm(v) <= REST_TOL)


def friction_damper(delta: np.ndarray, normals: np.ndarray, mu: float, tangents=None, convex: bool = False,
                    tol: float = 1e-9):
    """Generalized damper with Coulomb friction: motion and reaction for a commanded direction.

    Parameters
    ----------
    delta : (n,) commanded direction, scaled coordinates.
    normals : (m, n) unit generalized normals of the contacts.
    mu : Coulomb coefficient, >= 0.
    tangents : ``None`` for the widened cone, or (m, n) one generalized tangent per contact
        (:func:`contact_generators`) for the exact cone of planar contacts.
    convex : the contacts form a convex formation (free side a union of half-spaces).

    Returns
    -------
    v : (n,) the motion (zero when the part sticks).
    f : (n,) the reaction, ``v - delta``.
    active : tuple of the contacts kept (``N_k . v = 0`` and in touch), as :func:`pfplan.cones.damper`.

    >>> v, f, _ = friction_damper(np.array([np.sin(0.2), -np.cos(0.2)]), np.array([[0.0, 1.0]]), 0.3)
    >>> bool(np.allclose(v, 0.0))  # 11.5 deg off the normal, inside atan(0.3) = 16.7 deg: sticks
    True
    >>> v, f, _ = friction_damper(np.array([np.sin(0.5), -np.cos(0.5)]), np.array([[0.0, 1.0]]), 0.3)
    >>> round(float(v[0]), 9) == round(float(np.sin(0.5) - 0.3 * np.cos(0.5)), 9), round(float(v[1]), 12)
    (True, 0.0)
    """
    delta = np.asarray(delta, dtype=float)
    normals = np.asarray(normals, dtype=float).reshape(-1, len(delta))
    if mu == 0.0 or len(normals) == 0:
        return damper(delta, normals, convex, tol)
    if convex and len(normals) > 1:
        if np.any(normals @ delta >= -tol):
            return delta.copy(), np.zeros_like(delta), ()
        k = int(np.argmax(normals @ delta))  # the surface it slides on, off the other
        v, f, act = friction_damper(delta, normals[[k]], mu, None if tangents is None else tangents[[k]])
        return v, f, tuple(k for _ in act)
    if tangents is None:
        return _widened(delta, normals, mu, tol)
    return _exact(delta, normals, np.asarray(tangents, float).reshape(normals.shape), mu, tol)


def _widened(delta: np.ndarray, normals: np.ndarray, mu: float, tol: float):
    if len(normals) == 1:
        g = normals[0]
        lam = np.array([max(0.0, -float(delta @ g)) / float(g @ g)])
    else:
        lam, _ = nnls(normals.T, -delta)
    f0 = normals.T @ lam
    if norm(f0) <= tol:  # no contact pushed: the part leaves them
        return delta.copy(), np.zeros_like(delta), ()
    v0 = delta + f0
    active = tuple(int(k) for k in np.flatnonzero(np.abs(normals @ v0) <= 1e-7))
    speed, total = norm(v0), float(lam.sum())
    if speed <= mu * total + tol or (not _beyond_friction_cone(delta, speed, normals, mu)
                                     and in_friction_cone(-delta, normals, mu)):
        return np.zeros_like(delta), -delta, tuple(range(len(normals)))
    v = v0 * (1.0 - mu * total / speed)
    return v, v - delta, active


def _beyond_friction_cone(delta: np.ndarray, speed: float, normals: np.ndarray, mu: float) -> bool:
    """For :func:`_widened`: ``in_friction_cone(-delta, normals, mu)`` is certainly False. ``f = -delta / |delta|``
    is ``speed / |delta|`` from ``cone(normals)`` (``speed = |v0|``, the residual found); a point ``x`` of the
    rays' cone, ``sum_k c_k (N_k + mu u_k)`` (unit ``u_k``), is at most ``mu sum c_k <= mu |x| L`` from it
    (``L``: :func:`_cached_cone`), so ``f`` within ``e = 2 CONE_TOL`` of the rays' cone is within
    ``e + mu (1 + e) L`` of ``cone(normals)``. Beyond that by ``1e-9`` the NNLS residual exceeds ``CONE_TOL``."""
    size = norm(delta)
    if len(normals) < 2 or size <= STICK_TOL:  # one contact: decided by its angle; a null force: True
        return False
    _, bound = _cached_cone(np.ascontiguousarray(normals, float).tobytes(), len(delta), mu, None)
    e = 2.0 * CONE_TOL
    return bound < np.inf and speed / size > e + mu * (1.0 + e) * bound + 1e-9


def _exact(delta: np.ndarray, normals: np.ndarray, tangents: np.ndarray, mu: float, tol: float):
    m = len(normals)
    if np.all(normals @ delta >= -tol):  # no contact pushed
        return delta.copy(), np.zeros_like(delta), ()
    if in_friction_cone(-delta, normals, mu, tangents):
        return np.zeros_like(delta), -delta, tuple(range(m))
    best = None
    for modes in itertools.product(("separate", "stick", "forward", "back"), repeat=m):
        sol = _solve_mode(delta, normals, tangents, mu, modes, tol)
        if sol is not None and (best is None or np.linalg.norm(sol[1]) < np.linalg.norm(best[1]) - 1e-12):
            best = sol
    if best is None:  # no consistent sliding mode: taken to stick
        return np.zeros_like(delta), -delta, tuple(range(m))
    return best


def mode_system(normals, tangents, mu, modes):
    """``(cols, rows, kinds)`` of one contact mode: the reaction's columns (a stick's ``N`` and ``T``, a slide's
    ``N - mu s T``), the rows the motion must keep at zero (``N``, and a stick's ``T``), and what each unknown
    is (``("lam", k)``, ``("beta", k)``, ``("slide", k, s)``); a separating contact adds none."""
    cols, rows, kinds = [], [], []
    for k, mode in enumerate(modes):
        N, T = normals[k], tangents[k]
        if mode == "separate":
            continue
        rows.append(N)
        if mode == "stick":
            cols += [N, T]
            rows.append(T)
            kinds += [("lam", k), ("beta", k)]
        else:
            s = 1.0 if mode == "forward" else -1.0
            cols.append(N - mu * s * T)
            kinds.append(("slide", k, s))
    return cols, rows, kinds


def _solve_mode(delta, normals, tangents, mu, modes, tol):
    """The motion of one contact mode, or ``None`` when it breaks the law (module docstring)."""
    cols, rows, kinds = mode_system(normals, tangents, mu, modes)
    if not cols:
        v = delta.copy()
        return (v, np.zeros_like(v), ()) if np.all(normals @ v >= -tol) else None
    G, C = np.array(cols).T, np.array(rows)
    x, *_ = np.linalg.lstsq(C @ G, -C @ delta, rcond=None)
    v = delta + G @ x
    if np.linalg.norm(C @ v) > 1e-9 or np.linalg.norm(v) <= REST_TOL:
        return None
    lam = {}
    for kind, xi in zip(kinds, x):
        if kind[0] in ("lam", "slide"):
            lam[kind[1]] = xi
    for kind, xi in zip(kinds, x):
        k = kind[1]
        if lam[k] < -tol:
            return None
        if kind[0] == "beta" and abs(xi) > mu * lam[k] + tol:
            return None
        if kind[0] == "slide" and kind[2] * float(tangents[k] @ v) <= tol:
            return None
    for k, mode in enumerate(modes):
        if mode == "separate" and float(normals[k] @ v) < -tol:
            return None
    active = tuple(k for k, mode in enumerate(modes) if mode != "separate")
    return v, v - delta, active
