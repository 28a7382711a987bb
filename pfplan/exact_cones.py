"""The exact friction cone of a hypothesis under a turn, as rays (DESIGN.md §3, §4; issue 8).

With translations only a contact's friction cone in scaled coordinates is the round cone of
half-angle ``atan(mu)`` about its generalized normal (:mod:`pfplan.friction`, the *widened*
model), and the force regions widen each normal cone by that angle. With a turn it is not:
the friction force ``b t_W`` (``t_W`` tangent to the touching faces, ``|b| <= mu a``) maps to
``J^T t_W``, which is neither orthogonal to ``J^T n_W`` nor of its length. The contact's cone is

    {lam N + mu lam T b : |b| <= 1},   N = S^-1 J^T n_W / nu,   T = S^-1 J^T [t_1 t_2] / nu

(``nu = |S^-1 J^T n_W|``, :func:`pfplan.friction.contact_generators`), the cone over an ellipse
round ``N``. In a planar task (x, y, rz or x, z, ry) one of its axes is zero (a force out of
the plane of motion has no image), and the cone is exactly ``cone(N + mu T, N - mu T)``, ``T``
the tangent in that plane. Otherwise (four or five dofs) it is taken as the cone of
:data:`ELLIPSE_RAYS` rays on the ellipse's boundary (an inner approximation).

:func:`friction_rays_at` gives these rays for the basic contacts of a hypothesis at one
configuration; :meth:`pfplan.contact_space.ContactSpace.friction_rays_over` gathers them over
an SP, in place of the normals that the round widening takes.
"""

from __future__ import annotations

import numpy as np

from pfplan.kinematics import chain_at, point_jacobian

#: rays on the boundary of a contact's friction ellipse when both tangents act (past 3 dof)
ELLIPSE_RAYS = 8
#: a tangent's image below this fraction of the larger one is taken as none (exactly 0 in a planar task)
_FLAT = 1e-9


def exact_friction_cones(task) -> bool:
    """Whether a task's force regions are made of the exact friction cones (issue 8): friction and a
    rotational dof, below six dofs. Translations keep the round widening (exact there), and six dofs
    theirs (its identification reads :attr:`pfplan.pfstates.Partition.generators` as normals)."""
    return task.friction > 0.0 and any(task.rotational) and task.n < 6


def contact_rays(N: np.ndarray, T: np.ndarray, mu: float) -> np.ndarray:
    """Rays (k, n) of one contact's exact friction cone, from its unit generalized normal ``N`` (n,)
    and the generalized images ``T`` (2, n) of two orthonormal world tangents (module docstring).

    >>> sorted(contact_rays(np.array([0.0, 1.0, 0.0]), np.array([[1.0, 0.0, 1.0], [0.0, 0.0, 0.0]]), 0.5)
    ...        .round(9).tolist())
    [[-0.5, 1.0, -0.5], [0.5, 1.0, 0.5]]
    """
    _, s, vt = np.linalg.svd(np.asarray(T, float), full_matrices=False)
    if s[0] <= 1e-12:  # friction has no image: the normal alone
        return np.asarray(N, float)[None].copy()
    if s[1] <= _FLAT * s[0]:
        axes = (s[0] * vt[0])[None]
        return np.vstack([N + mu * axes, N - mu * axes])
    a = np.linspace(0.0, 2.0 * np.pi, ELLIPSE_RAYS, endpoint=False)
    return N + mu * (np.cos(a)[:, None] * (s[0] * vt[0]) + np.sin(a)[:, None] * (s[1] * vt[1]))


def _tangents(n_W: np.ndarray) -> np.ndarray:
    """(2, 3) an orthonormal basis of the plane orthogonal to the unit ``n_W``."""
    seed = np.eye(3)[int(np.argmin(np.abs(n_W)))]
    t1 = np.cross(n_W, seed)
    t1 /= np.linalg.norm(t1)
    return np.stack([t1, np.cross(n_W, t1)])


def friction_rays_at(contacts, q: np.ndarray, mu: float) -> np.ndarray:
    """(k, n) rays of the exact friction cones of ``contacts`` (:class:`pfplan.features.BasicContact`, of one
    task) at configuration ``q`` (dof units), all contacts' rays stacked; scaled coordinates, not normalized.

    Each contact's normal is :meth:`BasicContact.normal_at`'s (the same point and world normal)."""
    rays = [contact_rays(N, T, mu) for N, T in _generalized(contacts, q) if N is not None]
    return np.vstack(rays) if rays else np.zeros((0, len(q)))


def _generalized(contacts, q: np.ndarray):
    """Per contact ``(N, T)``: its unit generalized normal (n,) and the images (2, n) of two orthonormal world
    tangents over ``nu`` (module docstring); ``(None, None)`` where the normal has no image."""
    chain = chain_at(contacts[0].dofs, q)
    for c in contacts:
        n_W, p_contact, _ = c._frame(q, chain.X)
        J = point_jacobian(c.dofs, q, p_contact, chain)
        g = J.T @ n_W / c.scales
        nu = float(np.linalg.norm(g))
        if nu <= 1e-12:
            yield None, None
            continue
        yield g / nu, (J.T @ _tangents(n_W).T).T / c.scales / nu


def friction_tangents_at(contacts, q: np.ndarray) -> np.ndarray | None:
    """(m, n) one generalized tangent per contact at configuration ``q`` (dof units), for the exact damper of
    :func:`pfplan.friction.friction_damper` (``tangents``): the image of the world tangent in the plane of
    motion, whose friction rays are :func:`friction_rays_at`'s ``N +- mu T`` (a zero row where friction has no
    image). ``None`` when some contact's friction has images along two generalized directions (four or five
    dofs: the damper's exact mode takes one tangent a contact, and the widened cone is kept there).

    The sign of a row is arbitrary (the friction law is symmetric in it)."""
    rows = []
    for N, T in _generalized(contacts, q):
        if N is None:
            rows.append(np.zeros(len(q)))
            continue
        _, s, vt = np.linalg.svd(np.asarray(T, float), full_matrices=False)
        if s[0] <= 1e-12:
            rows.append(np.zeros(len(q)))
        elif s[1] <= _FLAT * s[0]:
            rows.append(s[0] * vt[0])
        else:
            return None
    return np.stack(rows)


def tangents_near(cs, h: int, q_hat: np.ndarray) -> np.ndarray | None:
    """(m, n) :func:`friction_tangents_at` for hypothesis ``h`` of contact space ``cs`` at the sample
    :meth:`~pfplan.contact_space.ContactSpace.normals_near` takes for ``q_hat`` (its rows those of the normals), for
    the exact friction damper; ``None`` without a turn, for ``free``, or where friction acts along two tangents.
    Not kept: the callers keep it per (SP, hypothesis)."""
    hyp = cs.hypotheses[h]
    if not hyp.rotates or hyp.is_free:
        return None
    _, k = cs.trees[h].query(np.asarray(q_hat, dtype=float) / cs.U, p=np.inf)
    return friction_tangents_at(hyp.contacts, hyp.points[k])
