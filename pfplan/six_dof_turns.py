"""The goal's turn range of a six-dof task, from its rotation slices (DESIGN.md §7; :mod:`pfplan.turn_guard`).

The 3-dof turn guard bounds the measured turn by the turns of the sampled configurations of the
hypotheses that touch every goal part. The merged six-dof hypotheses carry no samples; what the six-dof
analysis has instead is exact at each rotation: the slices (:mod:`pfplan.on_demand.rotation_slices`), where
every feature-pair contact is a set of convex pieces in translation, each face of a part's C-obstacle less
the other parts' open C-obstacles. So a rotation at which some piece touches every goal part is a turn at
which the part can rest on the goal's contacts, and

    the goal's turn range along a rotational dof is the interval about zero, the other turns at zero, of the
    rotations whose slice has a piece touching every goal part, found by bisection to ``TOLERANCE`` within
    the workspace's rotation range widened by the run's exit margin.

A square peg in a square hole then gets about +-0.03 rad (its tilt that the clearance allows over the hole's
depth), inside the workspace's +-0.05. Each axis is taken alone, the other turns at zero: a turn about one
axis narrows what the others allow, so the intervals bound the goal's turns (as the 3-dof range's min/max
of samples does). The bisection assumes the set of such rotations is an interval along each axis (true of a
peg in a hole: a turn that jams it against the walls at the floor jams it more when larger). Without a slice
at zero turn touching the goal (or without slices) the range is the workspace's rotation range narrowed by
``MARGIN`` times its half-width. The slices are built on a copy of the analysis's slice set, so the
analysis's own slices and hypothesis numbering are left as they were.
"""

from __future__ import annotations

import copy
import functools

import numpy as np

#: the bisection's resolution (rad)
TOLERANCE = 1e-3
#: without a goal slice at zero turn: the workspace's rotation range narrowed by this share of its half-width
MARGIN = 0.25
#: how far past the workspace the search reaches, in U (the run ends a measured pose 3 U outside it)
REACH = 3.0

_RANGES: dict[int, tuple] = {}  #: id(contact space) -> (the contact space, its range): computed once per analysis


@functools.cache
def _rotation_slices() -> type:
    """The ``RotationSlices`` class, imported once (:func:`is_six_dof` is asked at every decision)."""
    from pfplan.on_demand.rotation_slices import RotationSlices

    return RotationSlices


def is_six_dof(an) -> bool:
    """Whether ``an`` is a six-dof analysis on merged hypotheses (its contact space has rotation slices)."""
    return isinstance(getattr(an.cs, "slices", None), _rotation_slices())


def _probe(slices):
    """A copy of ``slices`` that builds slices without touching the original's kept slices and hypotheses."""
    probe = copy.copy(slices)
    probe.slices = {}
    probe.keys, probe.index, probe.contacts = list(slices.keys), dict(slices.index), dict(slices.contacts)
    return probe


def _touches_goal(probe, parts: set, rotation: np.ndarray) -> bool:
    """Whether the slice at ``rotation`` (rx, ry, rz) has a piece whose contacts touch every part in ``parts``
    (environment part indices)."""
    sl = probe._build(np.asarray(rotation, dtype=float))
    return any(parts <= {key[0] for key in probe.keys[h]} for h in set(sl.hyp.tolist()))


def slice_turn_range(an) -> tuple[np.ndarray, np.ndarray] | None:
    """``(lo, hi)`` (3,) each: the goal's turn range along rx, ry, rz (module docstring); ``None`` without
    slices, goal contacts, or a goal piece at zero turn."""
    cs, task = an.cs, an.task
    slices = getattr(cs, "slices", None)
    if slices is None or not task.goal.contacts:
        return None
    names = [p.name for p in task.environment]
    parts = {names.index(n) for n in task.goal.contacts}
    probe = _probe(slices)
    if not _touches_goal(probe, parts, np.zeros(3)):
        return None
    ws = np.asarray(task.workspace, dtype=float)[slices.r]
    reach = REACH * slices.U[slices.r]
    lo, hi = np.zeros(3), np.zeros(3)
    for axis in range(3):
        for sign, bound in ((-1.0, ws[axis, 0] - reach[axis]), (1.0, ws[axis, 1] + reach[axis])):
            inside, outside = 0.0, abs(bound)  # |turn|: the goal touched at ``inside``, not known at ``outside``
            at = np.zeros(3)
            at[axis] = sign * outside
            if _touches_goal(probe, parts, at):
                inside = outside
            while outside - inside > TOLERANCE:
                mid = 0.5 * (inside + outside)
                at[axis] = sign * mid
                if _touches_goal(probe, parts, at):
                    inside = mid
                else:
                    outside = mid
            (hi if sign > 0 else lo)[axis] = sign * inside
    return lo, hi


def kept_turn_range(an):
    """The range :func:`six_dof_turn_range` has computed (or been given, :func:`keep_turn_range`) for ``an`` in this
    process, else ``None``."""
    kept = _RANGES.get(id(an.cs))
    return kept[1] if kept is not None and kept[0] is an.cs else None


def keep_turn_range(an, found) -> None:
    """Take ``found`` as ``an``'s range (what :func:`six_dof_turn_range` gave for the same analysis and code in
    another process: :mod:`pfplan.run_store`) unless one is kept already."""
    if kept_turn_range(an) is None:
        _RANGES[id(an.cs)] = (an.cs, found)


def six_dof_turn_range(an):
    """``(dofs, lo, hi)`` for :class:`pfplan.turn_guard.TurnGuard`: the rotational dofs and the goal's turn
    range along each (:func:`slice_turn_range`), narrowed to the goal region where it bounds a turn, else
    the workspace's rotation range narrowed by :data:`MARGIN`; in every case within the workspace's rotation
    range (a goal that tilts further than the workspace, square-peg-002 of ``pfplan.six_dof_families``
    with seed 1: +-0.087 rad in +-0.042, had the guard act only where the run ends); computed once per
    analysis."""
    cs = an.cs
    kept = _RANGES.get(id(cs))
    if kept is not None and kept[0] is cs:
        return kept[1]
    task = an.task
    rot = np.flatnonzero(task.rotational)
    ws = np.asarray(task.workspace, dtype=float)[rot]
    found = slice_turn_range(an)
    if found is None:
        half = 0.5 * (ws[:, 1] - ws[:, 0])
        lo, hi = ws[:, 0] + MARGIN * half, ws[:, 1] - MARGIN * half
    else:
        order = [task.dofs.index(d) for d in ("rx", "ry", "rz")]  # the slices' rx, ry, rz -> task order
        lo, hi = np.empty(len(rot)), np.empty(len(rot))
        for i, dof in enumerate(rot):
            lo[i], hi[i] = found[0][order.index(dof)], found[1][order.index(dof)]
    if task.goal.region is not None:
        region = np.asarray(task.goal.region, dtype=float)
        lo, hi = np.maximum(lo, region[rot, 0]), np.minimum(hi, region[rot, 1])
    # a turn measured past the workspace is outside every state the plan has (and the bisection reaches to the
    # run's exit, REACH U past it: a range found there would let the guard act only as the run ends)
    lo, hi = np.maximum(lo, ws[:, 0]), np.minimum(hi, ws[:, 1])
    result = (rot, lo, hi)
    _RANGES[id(cs)] = (cs, result)
    return result
