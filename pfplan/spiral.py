"""The spiral-search baseline's parameters (``control.spiral``) and its search path (pure).

The industrial way to insert a peg whose hole is known only to ``±U`` (``pfplan compare``'s
``spiral`` mode, run by :mod:`models.baselines`):

1. **approach** the point on the insertion axis through the nominal goal, at the start's
   height along the insertion (position-controlled, stopping early on a contact force);
2. **guarded descent** along the insertion direction ``e`` at ``descent_speed`` until the
   force against it reaches ``contact_force``; a contact within ``U·|e| + drop`` of the nominal
   goal depth is the goal already;
3. **spiral search** in the plane normal to ``e``, pressing along ``e`` with ``force``
   (hybrid force/velocity control): an Archimedean spiral ``r = pitch·θ/2π`` around the
   contact point, at ``speed`` along the path, out to ``radius·|U|`` (U projected on the
   plane). For a 2-dof task the plane is the line normal to ``e``, and the path is the
   spiral's projection on it, ``r(θ) cos θ``: a back-and-forth search of growing amplitude.
   The hole is found when the part advances ``drop`` along ``e`` past the contact, or when
   the force across ``e`` reaches ``lateral_force`` (the part caught on the hole's edge);
4. **insertion**: pressing along ``e`` with ``force``, compliant across it, until the part
   rests within ``U·|e| + drop`` of the goal depth with ``contact_force`` against it.

The insertion direction is ``direction`` when given (scaled dof coordinates), else minus the
mean outward normal of the C-surfaces of the goal's parts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pfplan.errors import TaskError


@dataclass(frozen=True)
class Spiral:
    """Parameters of the spiral-search baseline (``control.spiral``; defaults shown)."""

    direction: tuple[float, ...] | None = None  #: insertion direction (scaled dofs); None: from the goal's normals
    descent_speed: float = 0.01  #: speed of the guarded moves (m/s)
    contact_force: float = 1.0  #: force against the insertion that ends a guarded move (N; 2·U_M of the shipped tasks)
    force: float = 2.0  #: force pressed along the insertion while searching and inserting (N)
    pitch: float = 0.0004  #: radial growth of the spiral per turn (m)
    speed: float = 0.01  #: speed along the spiral (m/s)
    radius: float = 1.5  #: the search gives up beyond this multiple of |U| in the search plane
    drop: float = 0.0002  #: advance along the insertion past the contact that means the hole is found (m)
    lateral_force: float = 4.0  #: force across the insertion that means the part caught the hole's edge (N)


def parse_spiral(value, n: int) -> Spiral:
    """The ``control.spiral`` mapping of a task with ``n`` dofs, checked.

    Raises
    ------
    TaskError
        An unknown key, a value that is not a positive number, a direction of the wrong
        length or zero: one line naming the key, the value and what is allowed.
    """
    key = "control.spiral"
    if not isinstance(value, dict):
        raise TaskError(f"{key}: expected a mapping, got {_show(value)}")
    allowed = tuple(Spiral.__dataclass_fields__)
    values = {}
    for k, v in value.items():
        if k not in allowed:
            name = k if isinstance(k, str) and k.isprintable() and k.strip() == k and k else repr(k)
            raise TaskError(f"{key}.{name}: unknown key; allowed keys here: {', '.join(allowed)}")
        if k == "direction":
            ok = isinstance(v, (list, tuple)) and len(v) == n and all(_real(x) for x in v)
            if not ok or not any(x != 0 for x in v):
                raise TaskError(f"{key}.direction: expected a non-zero list of {n} numbers (one per dof), "
                                f"got {_show(v)}")
            values[k] = tuple(float(x) for x in v)
        else:
            if not _real(v) or v <= 0:
                raise TaskError(f"{key}.{k}: expected a positive number, got {_show(v)}")
            values[k] = float(v)
    return Spiral(**values)


def _real(v) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)


def _show(v) -> str:
    text = repr(v) if isinstance(v, str) else str(v)
    return text if len(text) <= 80 else text[:77] + "..."


def plane_basis(e: np.ndarray) -> np.ndarray:
    """An orthonormal basis ``(n - 1, n)`` of the plane normal to the unit vector ``e``.

    >>> plane_basis(np.array([0.0, -1.0])).round(6).tolist()
    [[1.0, 0.0]]
    """
    e = np.asarray(e, float) / np.linalg.norm(e)
    n = len(e)
    # Householder-free: complete e with the axes least aligned with it, then Gram-Schmidt
    basis = []
    for i in np.argsort(np.abs(e)):
        v = np.eye(n)[i] - e * e[i]
        for b in basis:
            v = v - b * (b @ v)
        if np.linalg.norm(v) > 1e-9 and len(basis) < n - 1:
            basis.append(v / np.linalg.norm(v))
    return np.array(sorted(basis, key=lambda b: -np.max(np.abs(b))))


def spiral_offset(theta: float, pitch: float, basis: np.ndarray) -> np.ndarray:
    """The search path's offset from its centre at angle ``theta`` (rad): ``r(θ)(cos θ u₁ + sin θ u₂)``
    with ``r = pitch·θ/2π``; with one basis vector (2 dof) ``r(θ) cos θ u₁``.

    >>> spiral_offset(2 * np.pi, 0.001, np.array([[1.0, 0.0]])).round(9).tolist()
    [0.001, 0.0]
    """
    r = pitch * theta / (2 * np.pi)
    out = r * np.cos(theta) * basis[0]
    if len(basis) > 1:
        out = out + r * np.sin(theta) * basis[1]
    return out


def spiral_step(theta: float, pitch: float, speed: float, dt: float) -> float:
    """The angle after ``dt`` seconds at ``speed`` along the spiral (the radius floored at one pitch)."""
    r = max(pitch * theta / (2 * np.pi), pitch)
    return theta + speed * dt / r
