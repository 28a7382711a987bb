"""Wedges a state's SP has no state for: a transition rule of the exact friction cones under a turn (issue 8).

On the exact cone (:mod:`pfplan.damper_many`) a single contact under a turn does not stick where the
command's torque share lies off the plane of its fan: the part turns about the contact point, or slides
with a turn. The transition rules keep the widened, round cone's hold there
(:data:`pfplan.damper_motion.ROUND_STICKS`: the exact turn wedged pegs and made presses the hybrid spec
slid out of the workspace), so the rules do not see the turn the exact cone gives. But the turn is what the
simulated peg does: on peg_tilt_3dof (seed 1, branch ``damp8b``: damping trials 69, 95, stiffness 32, 69, 90)
the peg's lower left corner on the rim's wall (``d``, state ``dfhD_3``) turned clockwise about it under
``(-0.97, -0.22, -0.14)``, which the round cone holds, its right face into the shoulder's edge (``f``) where
the SP's label ``dfh`` has no hypothesis ``{d, f}`` although the contact space has one (under a turn the
label's formations are the flat projection's: BENCHMARKS.md, "Formation curves under a turn"): pressed on
both, the compliant contacts let it sink and turn on past the workspace's turn, and no state explained a
reading from then on. Main's plans have the same operator there; they reached ``dfhD_3`` less often.

:func:`wedge_jams` calls such a direction a jam of the state (the part may stop where no state reads it, as
:func:`pfplan.operators._jam`'s second rule has it), only on the rows the round hold overrides
(:attr:`pfplan.damper_motion.DamperMotion.freed`): elsewhere the rules are what they were. It is asked only where
the force regions are the exact friction cones (:func:`pfplan.exact_cones.exact_friction_cones`), so plans of
translations, of frictionless tasks and of six dofs are unchanged.
"""

from __future__ import annotations

import numpy as np

#: a motion counts as running into a surface when it points into it by more than this (scaled, unit motion)
INTO = 1e-9
#: a freed motion smaller than this is no motion (as :attr:`pfplan.damper_motion.DamperMotion.moving`)
MOVES = 1e-6


def wedge_jams(part, s, at, normals, surfaces, D: np.ndarray) -> np.ndarray:
    """(M,) the directions of ``D`` (M, n) under which force state ``s`` may wedge where its SP holds no state.

    A direction counts for a hypothesis ``h`` of ``s`` of one contact where the round cone's hold overrides the
    exact cone's motion (``at(h).freed``, :class:`pfplan.damper_motion.DamperMotion`) and that motion moves into
    the surface of a single-surface hypothesis ``h2`` of the SP's label (``V . n2 < 0``, ``n2`` its normal at the
    SP, ``normals(h2)``) such that a hypothesis of the contact space has both surfaces and no hypothesis of the
    label does. ``surfaces(h)``: the surfaces of ``normals(h)``'s rows (:func:`pfplan.operators.held_surfaces`).

    >>> from types import SimpleNamespace as NS
    >>> hyps = [NS(surfaces=()), NS(surfaces=(3,)), NS(surfaces=(5,)), NS(surfaces=(3, 5))]
    >>> part = NS(cs=NS(hypotheses=hyps), sps={0: NS(hypotheses=(0, 1, 2))})
    >>> freed = np.array([[0.0, -0.2, -1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])
    >>> at = lambda h: NS(freed=freed)
    >>> D = np.array([[-0.97, -0.22, -0.14], [-0.97, -0.22, 0.14], [-1.0, 0.0, 0.0]])
    >>> normals = lambda h: np.array([[1.0, 0.0, 0.0]]) if h == 1 else np.array([[-0.9, 0.1, 0.3]])
    >>> wedge_jams(part, NS(sp=0, hypotheses=(1,)), at, normals, lambda h: hyps[h].surfaces, D).tolist()
    [True, False, False]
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
        V = None
        for h2 in singles:
            both = mine | held[h2]
            if held[h2] <= mine or any(both <= t for t in held.values()) or not any(both <= t for t in formed):
                continue
            if V is None:
                V = at(h).freed
                if V is None:
                    break
                size = np.linalg.norm(V, axis=1)
                if not (size > MOVES).any():
                    break
            out |= (size > MOVES) & (V @ normals(h2)[0] < -INTO * size)
    return out
