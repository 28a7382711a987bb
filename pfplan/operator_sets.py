"""An operator set over the candidate directions (DESIGN.md §4): the direction the executor applies
(:func:`central_direction`, the one with the largest margin, turning least under rotation) and, in
2 dof, the set as arcs for the plan file and the tables (:func:`arcs_deg`).
"""

from __future__ import annotations

import numpy as np


#: with rotational dofs, the central direction is the least turning one among the directions whose
#: margin is at least this fraction of the set's largest (:func:`central_direction`)
TURN_MARGIN_FRACTION = 0.5


def central_direction(dirs, mask: np.ndarray, rotational=None) -> tuple[np.ndarray, float]:
    """The direction of ``mask`` with the largest angular margin to its boundary, and that margin.

    ``rotational`` (n,) bool marks the rotational dofs. When there are any, the direction returned
    is, among those of the set whose margin is at least :data:`TURN_MARGIN_FRACTION` of the largest,
    the one with the smallest rotational component (scaled; ties: the larger margin). Every direction
    of the set is sound for the plan; a command that turns the part less keeps the run nearer the
    measured orientation the plan was made for, where the widest-margin direction of a set made mostly
    of turns drives the part into a tilt that the simulated (compliant) contacts let grow past the
    workspace (BENCHMARKS.md, "Tasks with a rotational dof").
    """
    D = dirs.vectors
    inside = np.flatnonzero(mask)
    if len(inside) == 0:
        raise ValueError("empty operator set")
    outside = np.flatnonzero(~mask)
    if len(outside) == 0:
        return D[inside[0]], np.pi
    cos = np.max(D[inside] @ D[outside].T, axis=1)
    rotational = np.zeros(D.shape[1], bool) if rotational is None else np.asarray(rotational, bool)
    if not rotational.any():
        k = int(np.argmin(cos))
        return D[inside[k]], float(np.arccos(np.clip(cos[k], -1, 1)))
    margin = np.arccos(np.clip(cos, -1, 1))
    cand = np.flatnonzero(margin >= TURN_MARGIN_FRACTION * margin.max() - 1e-12)
    turn = np.round(np.linalg.norm(D[inside[cand]][:, rotational], axis=1), 3)
    k = int(cand[np.lexsort((-margin[cand], turn))[0]])
    return D[inside[k]], float(margin[k])


def arcs_deg(dirs, mask: np.ndarray) -> list[tuple[float, float]]:
    """2 dof: the operator set as arcs ``(from, to)`` in degrees, counter-clockwise."""
    if dirs.n != 2 or not mask.any():
        return []
    ang = dirs.angles_deg()
    m = len(mask)
    if mask.all():
        return [(0.0, 360.0)]
    start = int(np.flatnonzero(~mask)[0])
    out, run = [], None
    for k in range(1, m + 1):
        i = (start + k) % m
        if mask[i] and run is None:
            run = i
        if run is not None and (not mask[i] or k == m):
            last = (i - 1) % m if not mask[i] else i
            out.append((round(float(ang[run]), 2), round(float(ang[last]), 2)))
            run = None
    return out
