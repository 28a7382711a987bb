"""The damper motion of one contact hypothesis under every candidate direction (DESIGN.md §4).

:class:`DamperMotion` is the table the transition rules (:mod:`pfplan.operators`) ask of a
hypothesis at a configuration: per direction the motion and the reaction of the generalized
damper with the task's friction (:func:`pfplan.friction.friction_damper`), the contacts it keeps,
and whether a reaction lies within a slack of a force region (:meth:`DamperMotion.force_within`,
asked only on the rows a rule leaves, with the same answers bit for bit).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pfplan.damper_many import exact_damper_many, exact_damper_table, widened_damper_many
from pfplan.friction import friction_damper

#: :meth:`DamperMotion.force_within` on some rows: an angle this near (rad) the slack is decided as a whole
EDGE = 1e-9
#: one contact on the exact cone (:meth:`DamperMotion.of`): a command the widened, round cone stops (its motion at
#: most this) is stopped on the exact cone too. The exact cone frees such a command where its torque share lies
#: off the plane of the fan: the part turns about the contact point. That turn took peg_tilt_3dof's peg, its
#: corner on the rim's wall, into the shoulder's edge, a wedge its SP has no state for (damping trials 9, 17, 28 of
#: seed 1 on branch ``damp8``), and made pressing straight down on peg_hole_ry's rim a plan whose hybrid spec slid
#: the peg out of the workspace (hybrid trials 10, 13, 26); the round cone's stop is what main's plans were made on.
#: Where the round cone slides the part and the exact one turns it about the contact point, the workspace rule asks
#: both motions (:attr:`DamperMotion.widened`): the hybrid spec moves along the command's share in the contact's
#: tangent, as the round slide does (peg_hole_ry hybrid trial 13, a push down and out on the rim).
ROUND_STICKS = 1e-9


@dataclass
class DamperMotion:
    """The damper motion of one hypothesis under every candidate direction, and what it keeps."""

    V: np.ndarray  #: (M, n) motions
    F: np.ndarray  #: (M, n) reaction forces
    vnorm: np.ndarray  #: (M,) |v|
    fnorm: np.ndarray  #: (M,) |f|
    kept_hypothesis: np.ndarray  #: (M,) index of the hypothesis of the contacts kept, -1 if none
    by_kept: dict  #: frozenset of surfaces kept -> indices of the directions that keep them
    #: (M, n) one contact on the exact cone: the widened cone's motions, which the workspace rule asks too
    #: (:func:`pfplan.operators._leaving`); else None
    widened: np.ndarray | None = None
    #: (M, n) one contact on the exact cone: the exact cone's motion on the rows the widened cone's hold overrides
    #: (:data:`ROUND_STICKS`; zero elsewhere), which :func:`pfplan.wedge_jams.wedge_jams` asks; else None
    freed: np.ndarray | None = None
    _within: dict = field(default_factory=dict)
    _partial: dict = field(default_factory=dict)  #: key -> (rows asked so far, their answers), (M,) each
    _kept_in: dict = field(default_factory=dict)

    @classmethod
    def of(cls, hyp, normals: np.ndarray, D: np.ndarray, by_surfaces: dict, mu: float = 0.0,
           surfaces: tuple | None = None, tangents: np.ndarray | None = None) -> "DamperMotion":
        """The motions under every direction of ``D`` (M, n) of hypothesis ``hyp`` with contact normals ``normals``
        (rows: ``surfaces``, default ``hyp.surfaces``); ``by_surfaces`` names the hypothesis of a set of kept
        surfaces. ``tangents`` ((m, n), one generalized tangent per row of ``normals``): the exact friction cone
        (:func:`pfplan.friction.friction_damper`'s exact mode, issue 8), for one contact only where the widened
        cone has the command move (:data:`ROUND_STICKS`); ``None``: the widened cone."""
        surfaces = hyp.surfaces if surfaces is None else surfaces
        V, F = np.zeros_like(D), np.zeros_like(D)
        kept_h = np.full(len(D), -1)
        by_kept: dict = {}
        widened = freed = None
        if mu > 0.0 and len(normals) == 1:  # one contact: all directions at once
            V, F, active = widened_damper_many(D, normals[0], mu)
            if tangents is not None:  # the exact cone where the widened one has the command move (ROUND_STICKS)
                widened = V
                stuck = active & (np.linalg.norm(V, axis=1) <= ROUND_STICKS)
                V, F, active = exact_damper_many(D, normals[0], tangents[0], mu)
                freed = np.where(stuck[:, None], V, 0.0)
                V[stuck], F[stuck], active[stuck] = 0.0, -D[stuck], True
            kept = frozenset(surfaces)
            for key, rows in ((frozenset(), ~active), (kept, active)):
                if rows.any():
                    by_kept[key] = list(np.flatnonzero(rows))
            kept_h[active] = by_surfaces.get(kept, -1)
        else:
            if mu > 0.0 and tangents is not None:  # the exact cones: every mode solved for all directions at once
                V, F, acts = exact_damper_table(D, normals, tangents, mu, hyp.convex)
            else:
                acts = []
                for j in range(len(D)):
                    V[j], F[j], act = friction_damper(D[j], normals, mu, convex=hyp.convex)
                    acts.append(act)
            for j, act in enumerate(acts):
                kept = frozenset(surfaces[k] for k in act)
                by_kept.setdefault(kept, []).append(j)
                if kept:
                    kept_h[j] = by_surfaces.get(kept, -1)
        vnorm = np.linalg.norm(V, axis=1)
        fnorm = np.linalg.norm(F, axis=1)
        return cls(V, F, vnorm, fnorm, kept_h, {k: np.array(js) for k, js in by_kept.items()}, widened,
                   freed)

    def __post_init__(self):
        # asked for every (state, neighbour) pair: computed once per motion table
        self.moving = self.vnorm > 1e-6  #: (M,) the part moves
        self.Vhat = self.V / np.where(self.vnorm > 0, self.vnorm, 1.0)[:, None]  #: (M, n) unit motions
        self.pushing = self.fnorm > 1e-9  #: (M,) the reaction is non-zero
        #: (M, n) unit reactions where pushing (row by row the quotient :meth:`force_within` takes)
        self.Fhat = self.F / np.where(self.pushing, self.fnorm, 1.0)[:, None]

    def kept_in(self, hypotheses: frozenset) -> np.ndarray:
        """(M,) whether the contacts kept form one of ``hypotheses`` (indices)."""
        if hypotheses not in self._kept_in:
            self._kept_in[hypotheses] = np.isin(self.kept_hypothesis, list(hypotheses))
        return self._kept_in[hypotheses]

    def force_within(self, key: str, region: np.ndarray, slack: float, rows: np.ndarray | None = None) -> np.ndarray:
        """(M,) whether the reaction is non-zero and within ``slack`` (rad) of ``region`` (k, n).

        With ``rows`` ((M,) bool) only those directions are asked: the answer holds there and is
        ``False`` elsewhere (the callers AND it with ``rows``). The rows' angles are then taken from
        a product of those rows alone, whose last bits may differ from the whole product's; where
        any lies within :data:`EDGE` of ``slack`` the whole product is taken, as without ``rows``,
        so the answers are the same bit for bit.
        """
        if key in self._within:
            return self._within[key] if rows is None else self._within[key] & rows
        if rows is None or 2 * np.count_nonzero(rows) > len(rows):
            pushing = self.pushing
            fhat = self.F[pushing] / self.fnorm[pushing][:, None]
            ok = np.zeros(len(self.F), bool)
            ok[pushing] = np.arccos(np.clip(np.max(fhat @ region.T, axis=1), -1.0, 1.0)) <= slack
            self._within[key] = ok
            self._partial.pop(key, None)
            return ok if rows is None else ok & rows
        if key not in self._partial:
            self._partial[key] = (np.zeros(len(self.F), bool), np.zeros(len(self.F), bool))
        asked, ok = self._partial[key]
        idx = np.flatnonzero(rows & ~asked & self.pushing)
        if len(idx):
            ang = np.arccos(np.clip(np.max(self.Fhat[idx] @ region.T, axis=1), -1.0, 1.0))
            if np.any(np.abs(ang - slack) <= EDGE):
                return self.force_within(key, region, slack) & rows
            ok[idx] = ang <= slack
        asked |= rows
        return ok & rows
