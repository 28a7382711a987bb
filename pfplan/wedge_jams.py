"""Wedges a state's SP has no state for: a transition rule of the exact friction cones under a turn (issue 8).

On the exact cone (:mod:`pfplan.exact_damper`) a single contact under a turn does not stick where the
command's torque share lies off the plane of its fan: the part turns about the contact point, or slides
with a turn. Such a motion may run into another surface of the SP's label, and where the contact space
has the two contacts' formation but the SP's label does not (under a turn the label's formations are the
flat projection's, which misses parts of the curve where two curved C-surfaces meet: BENCHMARKS.md,
"Formation curves under a turn") no state of the SP holds the part once it meets that surface: it wedges
on both contacts, pressed, and every reading it then gives is one no state explains. peg_tilt_3dof,
damping trials 9, 17 and 28 of seed 1 on branch ``damp8``: the peg's lower left corner on the rim's wall
(``d``) turned clockwise about it under ``(-0.97, -0.22, -0.14)``, its right face into the shoulder's
edge (``f``), where the SP ``df`` has no hypothesis ``{d, f}``; the round cone has that command stick,
so the planner never chose it there.

:func:`wedge_jams` calls such a direction a jam of the state (the part may stop where no state reads
it, as :func:`pfplan.operators._jam`'s second rule has it), for the directions the exact cone frees: a
single contact's command that the widened, round cone has stick (:func:`pfplan.friction.widened_damper_many`)
and the exact one moves. Elsewhere the rules are those the round cone had (a motion into a surface with no
formation in the label was met there too, and the shipped rotating tasks' trials were at 95-100 %); asked of
every motion, the rule made peg_tilt_3dof's jam pairs (state, direction) 16 times as many (24,712 ->
393,092). It is asked only where the force regions are the exact friction cones
(:func:`pfplan.exact_cones.exact_friction_cones`), so plans of translations, of frictionless tasks and of six
dofs are unchanged.
"""

from __future__ import annotations

import numpy as np

from pfplan.friction import widened_damper_many

#: a motion counts as running into a surface when it points into it by more than this (scaled, unit motion)
INTO = 1e-9


def wedge_jams(part, s, at, normals, surfaces, D: np.ndarray, mu: float) -> np.ndarray:
    """(M,) the directions of ``D`` (M, n) under which force state ``s`` may wedge where its SP holds no state.

    A direction counts for a hypothesis ``h`` of ``s`` of one contact where the widened cone of friction ``mu``
    has it stick, the damper motion of ``h`` on the exact cone (``at(h)``,
    :class:`pfplan.damper_motion.DamperMotion`) moves, and it moves into the surface of a single-surface
    hypothesis ``h2`` of the SP's label (``V . n2 < 0``, ``n2`` its normal at the SP, ``normals(h2)``) such that a
    hypothesis of the contact space has both surfaces and no hypothesis of the label does.
    ``surfaces(h)``: the surfaces of ``normals(h)``'s rows (:func:`pfplan.operators.held_surfaces`).

    >>> from types import SimpleNamespace as NS
    >>> hyps = [NS(surfaces=()), NS(surfaces=(3,)), NS(surfaces=(5,)), NS(surfaces=(3, 5))]
    >>> part = NS(cs=NS(hypotheses=hyps), sps={0: NS(hypotheses=(0, 1, 2))})
    >>> V = np.array([[0.0, -0.2, -1.0], [0.0, 0.0, 1.0]])
    >>> at = lambda h: NS(V=V, moving=np.array([True, True]))
    >>> D = np.array([[-0.97, -0.22, -0.14], [-0.97, -0.22, 0.14]])
    >>> normals = lambda h: np.array([[1.0, 0.0, 0.0]]) if h == 1 else np.array([[-0.9, 0.1, 0.3]])
    >>> wedge_jams(part, NS(sp=0, hypotheses=(1,)), at, normals, lambda h: hyps[h].surfaces, D, 0.3).tolist()
    [True, False]
    """
    out = np.zeros(len(D), bool)
    cs = part.cs
    label = part.sps[s.sp].hypotheses
    held = {h: frozenset(surfaces(h)) for h in label}
    formed = [frozenset(h.surfaces) for h in cs.hypotheses if len(h.surfaces) > 1]
    singles = [h for h in label if len(held[h]) == 1]
    for h in s.hypotheses:
        mine = frozenset(surfaces(h))
        if len(mine) != 1:
            continue
        freed = None
        for h2 in singles:
            both = mine | held[h2]
            if held[h2] <= mine or any(both <= t for t in held.values()) or not any(both <= t for t in formed):
                continue
            if freed is None:
                dh = at(h)
                V, _, kept = widened_damper_many(D, normals(h)[0], mu)
                freed = dh.moving & kept & (np.linalg.norm(V, axis=1) <= 1e-6)
                if not freed.any():
                    break
                size = np.linalg.norm(dh.V, axis=1)
            out |= freed & (dh.V @ normals(h2)[0] < -INTO * size)
    return out
