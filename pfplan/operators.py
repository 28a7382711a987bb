"""State transition operators (DESIGN.md §4): which commanded directions may produce what.

For every PF-state ``s`` and every candidate direction ``delta`` this module decides the
possible successor states (among the CGraph neighbours of ``s``) and whether ``delta``
jams in ``s`` or leaves the workspace. Both are failures outside goal states and are
excluded from every transition operator set ``TS``.

The rules (``R_s`` the force directions of ``s``, ``n_sc`` the frontier normals from the SP
of ``s`` into that of ``c``, ``v_h`` the damper motion of hypothesis ``h`` with the task's
friction, :func:`pfplan.friction.friction_damper`, which is :func:`pfplan.cones.damper` at
``mu = 0``):

==========================  =========================================================
null -> null, other SP      ``delta . n_sc >= 0`` for some frontier normal
null -> force, same SP      ``delta . d <= 0`` for some ``d`` in ``R_c``
force -> null, same SP      ``delta . d >= 0`` for some ``d`` in ``R_s``, or the damper
                            motion of some ``h`` of ``s`` separates all its contacts
force -> force, other SP    ``delta . d <= 0`` for some ``d`` in ``R_s``, and for some ``h``
                            of ``s`` whose kept contacts form a hypothesis of ``c``,
                            ``v_h . n_sc >= 0`` and the force lies within ``U_phi`` of ``R_c``
force -> force, same SP     the damper motion of some ``h`` of ``s`` keeps, breaks or makes
                            contacts so that the resulting hypothesis is one of ``c`` and
                            its force lies within ``U_phi`` of ``R_c`` (paper case B2)
jam in force state ``s``    the damper with friction may stop the part with a reaction ``s`` reads:
                            ``-delta`` in ``R_s``, the friction-widened cones widened by ``U_phi``;
                            or, with ``mu > 0``, the damper of some ``h`` of ``s`` sticks and its
                            reaction lies within ``U_phi`` of no force region of the SP holding ``h``
leaving the workspace       the SP of ``s`` touches the workspace boundary and the motion
                            (``delta``, or ``v_h`` in a force state) points out of it by more
                            than ``EXIT_TOLERANCE_DEG``
==========================  =========================================================
"""

from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from pfplan.friction import friction_damper, widened_damper_many
from pfplan.cgraph import Frontiers
from pfplan.pfstates import Partition, PFState

TOL = 1e-9
#: :meth:`_Motion.force_within` on some rows: an angle this near (rad) the slack is decided as a whole
EDGE = 1e-9
#: motion within this angle of a workspace face is taken to stay inside the workspace (deg)
EXIT_TOLERANCE_DEG = 1.0


@dataclass
class TransitionModel:
    """Successor masks over the candidate directions for every PF-state."""

    part: Partition
    cgraph: nx.Graph
    frontiers: Frontiers
    successors: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)  #: s -> c -> (M,) bool
    jam: dict[str, np.ndarray] = field(default_factory=dict)  #: s -> (M,) bool
    exit: dict[str, np.ndarray] = field(default_factory=dict)  #: s -> (M,) bool
    _stacked: dict = field(default_factory=dict, repr=False, compare=False)

    def bad(self, name: str) -> np.ndarray:
        """Directions that jam in ``name`` or leave the workspace from it."""
        return self.jam[name] | self.exit[name]

    def successor_set(self, name: str, mask: np.ndarray) -> set[str]:
        """Possible successors of ``name`` under any direction of ``mask``."""
        if name not in self._stacked:  # the successor masks of a state as one (K, M) array
            succ = self.successors[name]
            self._stacked[name] = (list(succ), np.array(list(succ.values()), bool).reshape(len(succ), -1))
        names, masks = self._stacked[name]
        return {names[k] for k in np.flatnonzero((masks & mask).any(axis=1))}

    def successor_count(self, name: str) -> np.ndarray:
        """(M,) number of possible successors of each direction."""
        return np.sum([m for m in self.successors[name].values()], axis=0) if self.successors[name] else \
            np.zeros(len(self.part.dirs), int)


@dataclass
class _Motion:
    """The damper motion of one hypothesis under every candidate direction, and what it keeps."""

    V: np.ndarray  #: (M, n) motions
    F: np.ndarray  #: (M, n) reaction forces
    vnorm: np.ndarray  #: (M,) |v|
    fnorm: np.ndarray  #: (M,) |f|
    kept_hypothesis: np.ndarray  #: (M,) index of the hypothesis of the contacts kept, -1 if none
    by_kept: dict  #: frozenset of surfaces kept -> indices of the directions that keep them
    _within: dict = field(default_factory=dict)
    _partial: dict = field(default_factory=dict)  #: key -> (rows asked so far, their answers), (M,) each
    _kept_in: dict = field(default_factory=dict)

    @classmethod
    def of(cls, hyp, normals: np.ndarray, D: np.ndarray, by_surfaces: dict, mu: float = 0.0) -> "_Motion":
        V, F = np.zeros_like(D), np.zeros_like(D)
        kept_h = np.full(len(D), -1)
        by_kept: dict = {}
        if mu > 0.0 and len(normals) == 1:  # one contact: all directions at once
            V, F, active = widened_damper_many(D, normals[0], mu)
            kept = frozenset(hyp.surfaces)
            for key, rows in ((frozenset(), ~active), (kept, active)):
                if rows.any():
                    by_kept[key] = list(np.flatnonzero(rows))
            kept_h[active] = by_surfaces.get(kept, -1)
        else:
            for j in range(len(D)):
                v, f, act = friction_damper(D[j], normals, mu, convex=hyp.convex)
                V[j], F[j] = v, f
                kept = frozenset(hyp.surfaces[k] for k in act)
                by_kept.setdefault(kept, []).append(j)
                if kept:
                    kept_h[j] = by_surfaces.get(kept, -1)
        vnorm = np.linalg.norm(V, axis=1)
        fnorm = np.linalg.norm(F, axis=1)
        return cls(V, F, vnorm, fnorm, kept_h, {k: np.array(js) for k, js in by_kept.items()})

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


def _boundary_normals(part: Partition) -> dict[int, np.ndarray]:
    """For each SP, the outward (scaled) normals of the workspace faces it touches."""
    out: dict[int, list] = {}
    g = part.sp_grid
    n = g.ndim
    for ax in range(n):
        for side, sl in ((-1, 0), (1, -1)):
            face = np.take(g, sl, axis=ax)
            for sp in np.unique(face[face >= 0]):
                e = np.zeros(n)
                e[ax] = side
                out.setdefault(int(sp), []).append(e)
    return {k: np.asarray(v) for k, v in out.items()}


def build_transitions(part: Partition, cgraph: nx.Graph, fr: Frontiers) -> TransitionModel:
    """Evaluate the rules of the module docstring for all states and directions."""
    cs = part.cs
    D = part.dirs.vectors
    M = len(D)
    task = part.task
    u_phi = task.uncertainty.force_angle
    slack = u_phi + 0.5 * part.dirs.spacing
    bnormals = _boundary_normals(part)
    model = TransitionModel(part=part, cgraph=cgraph, frontiers=fr)

    by_surfaces = {frozenset(h.surfaces): i for i, h in enumerate(cs.hypotheses)}
    # damper motions per contact hypothesis and its normals (at a configuration of the state)
    motion: dict[tuple[int, bytes], _Motion] = {}

    def dampers(h: int, normals: np.ndarray) -> "_Motion":
        key = (h, normals.tobytes())
        if key not in motion:
            motion[key] = _Motion.of(cs.hypotheses[h], normals, D, by_surfaces, task.friction)
        return motion[key]

    states = {s.name: s for s in part.states}
    # the normals of a hypothesis at the configuration of an SP, asked for every pair of states
    # and hypothesis: found once per (SP, hypothesis)
    sp_normals: dict[tuple[int, int], np.ndarray] = {}

    # per force state, the least and the largest delta . d over its region, for every direction
    # delta: asked for the state itself and by the null state of its SP (null -> force)
    reaches: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # of the SP being done
    current_sp = None

    def reach_of(st: PFState) -> tuple[np.ndarray, np.ndarray]:
        if st.index not in reaches:
            dots = D @ D[st.directions].T
            reaches[st.index] = (dots.min(axis=1), dots.max(axis=1))
        return reaches[st.index]

    for s in part.states:
        if s.sp != current_sp:  # an SP's states come together: the reaches kept are the last SP's
            reaches.clear()
            current_sp = s.sp
        q_s = part.sp_configuration(s.sp)

        def normals(h: int, q_s=q_s, sp=s.sp) -> np.ndarray:
            if (sp, h) not in sp_normals:
                sp_normals[(sp, h)] = cs.normals_near(h, q_s)
            return sp_normals[(sp, h)]

        def at(h: int) -> _Motion:
            return dampers(h, normals(h))

        succ: dict[str, np.ndarray] = {}
        # per direction delta: the least and the largest delta . d over the force region of s
        reach = reach_of(s) if not s.null_force else None
        for cname in cgraph.neighbors(s.name):
            c = states[cname]
            succ[cname] = _rule(part, model, s, c, reach, D, at, normals, by_surfaces, slack, reach_of)
        model.successors[s.name] = succ
        if s.null_force:
            model.jam[s.name] = np.zeros(M, bool)
        else:
            model.jam[s.name] = _jam(part, states, s, reach, at, slack, task.friction)
        ex = np.zeros(M, bool)
        out_tol = np.sin(np.radians(EXIT_TOLERANCE_DEG))
        outward = bnormals.get(s.sp)
        if outward is not None:
            if s.null_force:
                ex = np.any(D @ outward.T > out_tol, axis=1)
            else:
                for h in s.hypotheses:
                    V = at(h).V
                    ex |= np.any(V @ outward.T > out_tol * np.linalg.norm(V, axis=1, keepdims=True), axis=1)
        model.exit[s.name] = ex
    return model


def _jam(part: Partition, states: dict, s: PFState, reach, dampers, slack: float,
         mu: float) -> np.ndarray:
    """(M,) directions under which the part may stop in force state ``s`` (the module docstring).

    Stopped, the part shows the reaction ``-delta``; it stops in ``s`` when that reaction is
    one ``s`` reads, ``-delta`` within half the direction spacing of ``R_s`` (the region is
    sampled): ``max_d (-delta . d) = -min_d (delta . d) >= cos(spacing / 2)``. ``R_s`` holds
    the reactions within ``U_phi`` of the friction-widened cones of its hypotheses
    (:mod:`pfplan.pfstates`), so this is the friction damper's stick test taken over the
    possible normals of ``s`` as the paper takes them (any direction within ``U_phi`` of a
    hypothesis's cone): for a contact of normal ``n'`` the damper with friction sticks when
    ``-delta`` lies within ``atan(mu)`` of ``n'``. Without friction it is the paper's
    ``-delta in R_s``. (The friction angle is not added a second time: ``R_s`` has it.)

    With friction the damper of each hypothesis ``h`` is asked too, as its cone may reach past
    the widening of the force regions (an exact cone, or the sum of several contacts' cones):
    where it sticks with a reaction that no force state of the SP holding ``h`` reads (within
    ``U_phi`` and half the spacing), the part stops in ``s`` and no state explains it: a jam
    as well. A reaction read in another state holding ``h`` is that state's business (the
    same-SP transition rule, or the force jumps that ``tests/test_operators.py`` lists), as
    without friction, so the jam set tends to the frictionless one as ``mu`` goes to 0.
    """
    jam = -reach[0] >= np.cos(0.5 * part.dirs.spacing) - TOL
    if mu == 0.0:
        return jam
    same_sp = [c for c in states.values() if c.sp == s.sp and not c.null_force]
    D = part.dirs.vectors
    for h in s.hypotheses:
        dh = dampers(h)
        read = np.zeros(len(D), bool)
        for c in same_sp:
            if h in c.hypotheses:
                read |= dh.force_within(c.name, D[c.directions], slack, ~dh.moving)
        jam |= ~dh.moving & ~read
    return jam


def _rule(part: Partition, model: TransitionModel, s: PFState, c: PFState, reach, D, dampers, normals,
          by_surfaces, slack, reach_of=None) -> np.ndarray:
    """Directions of ``D`` that may take ``s`` to ``c``; ``dampers(h)`` and ``normals(h)`` give the
    damper motions and the normals of hypothesis ``h`` at a configuration of ``s``; ``reach_of(c)``
    the least and the largest ``delta . d`` over the region of force state ``c``."""
    M = len(D)
    fr = model.frontiers
    cs = part.cs
    if s.null_force:
        if c.sp != s.sp:  # null -> null across a frontier
            nrm = fr.normals.get((s.sp, c.sp))
            return np.any(D @ nrm.T >= -TOL, axis=1) if nrm is not None else np.zeros(M, bool)
        # null -> force, same SP: pushing against a possible normal
        least = reach_of(c)[0] if reach_of is not None else np.min(D @ D[c.directions].T, axis=1)
        return least <= TOL
    # from a force state
    if c.null_force:
        if c.sp != s.sp:
            return np.zeros(M, bool)  # not contiguous
        lost = reach[1] >= -TOL  # pulling away: contact may be lost
        for h in s.hypotheses:  # or every contact of a hypothesis separates (off a convex edge)
            lost |= dampers(h).fnorm <= 1e-9
        return lost
    rc = D[c.directions]
    out = np.zeros(M, bool)
    push = reach[0] <= TOL
    c_hyps = frozenset(c.hypotheses)
    label_hyps = set(part.sps[s.sp].hypotheses)
    nrm = fr.normals.get((s.sp, c.sp)) if c.sp != s.sp else None
    for h in s.hypotheses:
        dh = dampers(h)
        kept_in_c = dh.kept_in(c_hyps)
        # the reaction lies within slack of R_c: asked where the rest of each rule holds
        if c.sp != s.sp:
            if nrm is not None:
                along = np.any(dh.Vhat @ nrm.T >= -TOL, axis=1)
                rest = push & dh.moving & kept_in_c & along
                out |= dh.force_within(c.name, rc, slack, rest)
            continue
        # same SP, force -> force
        resting = ~dh.moving & (h in c_hyps)
        kept = dh.moving & kept_in_c  # contacts kept or some broken, force within reach of R_c
        out |= dh.force_within(c.name, rc, slack, resting | kept)
        todo = dh.moving & ~out
        hyp_surfaces = frozenset(cs.hypotheses[h].surfaces)
        for h2 in c.hypotheses:
            if not todo.any():
                break
            s2 = frozenset(cs.hypotheses[h2].surfaces)
            if h2 == h or not s2:
                continue
            if len(s2) == 1 and len(hyp_surfaces) == 1:
                # over a convex edge, from one surface onto the other of a formation in the label
                joint = by_surfaces.get(hyp_surfaces | s2)
                if joint is None or joint not in label_hyps or not cs.hypotheses[joint].convex:
                    continue
                nq = normals(h2)[0]
                geometric = (dh.V @ nq < -TOL) & (D @ nq <= TOL)
            else:
                geometric = np.zeros(M, bool)
                for kept, js in dh.by_kept.items():  # a contact is made on top of those kept
                    if not kept < s2:
                        continue
                    made = normals(h2)[[i for i, k in enumerate(cs.hypotheses[h2].surfaces) if k not in kept]]
                    geometric[js] = np.any(dh.V[js] @ made.T < -TOL, axis=1)
            hit = dampers(h2).force_within(c.name, rc, slack, todo & geometric)
            out |= hit
            todo &= ~hit
    return out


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
