"""State transition operators (DESIGN.md §4): which commanded directions may produce what.

For every PF-state ``s`` and every candidate direction ``delta`` this module decides the
possible successor states (among the CGraph neighbours of ``s``) and whether ``delta``
jams in ``s`` or leaves the workspace. Both are failures outside goal states and are
excluded from every transition operator set ``TS``.

The rules (``R_s`` the force directions of ``s``, ``n_sc`` the frontier normals from the SP
of ``s`` into that of ``c``, ``v_h`` the damper motion of hypothesis ``h`` with the task's
friction, :func:`pfplan.friction.friction_damper`, which is :func:`pfplan.cones.damper` at
``mu = 0``; with friction and a turn below six dofs on the exact friction cones, the generalized
tangents of :func:`held_tangents`, the force regions' rays; else on the widened, round cone):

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
                            reaction lies within ``U_phi`` of no force region of the SP holding ``h``;
                            or, on the exact cones, a turn the round hold hides wedges (:mod:`pfplan.wedge_jams`)
leaving the workspace       the SP of ``s`` touches the workspace boundary and the motion
                            (``delta``, or ``v_h`` in a force state) points out of it by more
                            than ``EXIT_TOLERANCE_DEG``; in a state where that leaves no
                            direction, by more than the candidate set's axis gap
                            (:func:`axis_gap_deg`)
==========================  =========================================================

The axis gap: an SP that touches the faces on both sides of every axis but one (free space
between two workspace walls and below its ceiling) can stay inside only by moving along that
axis. The ring of 2 dof has a direction within 0.01 degrees of each axis, but the golden-spiral
sphere of 3 dof has none within 1 degree (1.2-1.9 degrees on the 2,578 directions of
``directions: 360``), so the 1-degree test alone leaves such a state no direction at all. (Up to 3 dof: the six-dof
candidate sets, built from the normals (:mod:`pfplan.on_demand.local_directions`), keep the
1-degree test everywhere.)

The damper motions the rules ask are tables of :mod:`pfplan.damper_motion`; the central direction
of an operator set is :func:`pfplan.operator_sets.central_direction`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from pfplan.cgraph import Frontiers
from pfplan.damper_motion import DamperMotion
from pfplan.exact_cones import exact_friction_cones, tangents_near
from pfplan.pfstates import Partition, PFState
from pfplan.wedge_jams import wedge_jams

TOL = 1e-9
#: motion within this angle of a workspace face is taken to stay inside the workspace (deg)
EXIT_TOLERANCE_DEG = 1.0


def axis_gap_deg(D: np.ndarray) -> float:
    """The largest angle (deg) between a coordinate axis direction ``±e_i`` and its nearest
    candidate among the rows of ``D`` ((M, n) unit vectors).

    >>> round(axis_gap_deg(np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])), 6)
    0.0
    """
    n = D.shape[1]
    axes = np.vstack([np.eye(n), -np.eye(n)])
    return float(np.degrees(np.arccos(np.clip((axes @ D.T).max(axis=1), -1.0, 1.0))).max())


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


def build_transitions(part: Partition, cgraph: nx.Graph, fr: Frontiers,
                      boundary: dict[int, np.ndarray] | None = None) -> TransitionModel:
    """Evaluate the rules of the module docstring for all states and directions.

    ``boundary`` maps an SP to the outward (scaled) normals of the workspace faces it may leave by
    (default: every face of the grid it touches).
    """
    cs = part.cs
    D = part.dirs.vectors
    M = len(D)
    task = part.task
    u_phi = task.uncertainty.force_angle
    slack = u_phi + 0.5 * part.dirs.spacing
    bnormals = _boundary_normals(part) if boundary is None else boundary
    out_tol = np.sin(np.radians(EXIT_TOLERANCE_DEG))
    # a hair over the gap, so the candidate nearest the worst axis passes; up to 3 dof (the dense
    # sets of pfplan.directions); the six-dof sets are built from the normals and were not checked
    gap = axis_gap_deg(D) + 1e-3 if task.n <= 3 else 0.0
    wide_tol = np.sin(np.radians(max(EXIT_TOLERANCE_DEG, gap)))
    model = TransitionModel(part=part, cgraph=cgraph, frontiers=fr)
    exact = exact_friction_cones(task)  # the round hold's hidden turns (pfplan.wedge_jams)

    by_surfaces = {frozenset(h.surfaces): i for i, h in enumerate(cs.hypotheses)}
    # damper motions per contact hypothesis and its normals (at a configuration of the state)
    motion: dict[tuple[int, bytes], DamperMotion] = {}

    # per SP whose hypotheses are cut down to the contacts its cells hold: the contacts kept name the
    # hypothesis whose held contacts they are, as they name a whole hypothesis's elsewhere
    sp_by_surfaces: dict[int, dict] = {}

    def by_surfaces_in(sp: int) -> dict:
        if sp not in sp_by_surfaces:
            found = dict(by_surfaces)
            for h in part.sps[sp].hypotheses:
                if part.contacts_held(sp, h) is not None:
                    found.setdefault(frozenset(held_surfaces(part, sp, h)), h)
            sp_by_surfaces[sp] = found
        return sp_by_surfaces[sp]

    def dampers(h: int, normals: np.ndarray, sp: int, tangents: np.ndarray | None) -> "DamperMotion":
        cut = part.contacts_held(sp, h) is not None
        key = (h, sp, normals.tobytes()) if cut else (h, normals.tobytes())
        if tangents is not None:
            key += (tangents.tobytes(),)
        if key not in motion:
            motion[key] = DamperMotion.of(cs.hypotheses[h], normals, D, by_surfaces_in(sp) if cut else by_surfaces,
                                          task.friction, surfaces=held_surfaces(part, sp, h), tangents=tangents)
        return motion[key]

    states = {s.name: s for s in part.states}
    made: dict = {}  # (SP, h, h2) -> what _making finds
    # the normals of a hypothesis at the configuration of an SP, asked for every pair of states
    # and hypothesis: found once per (SP, hypothesis)
    sp_normals: dict[tuple[int, int], np.ndarray] = {}
    sp_tangents: dict[tuple[int, int], np.ndarray | None] = {}  # the same for their tangents (exact cones)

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
                sp_normals[(sp, h)] = held_normals(part, sp, h, q_s)
            return sp_normals[(sp, h)]

        def at(h: int, q_s=q_s, sp=s.sp) -> DamperMotion:
            if (sp, h) not in sp_tangents:
                sp_tangents[(sp, h)] = held_tangents(part, sp, h, q_s)
            return dampers(h, normals(h), sp, sp_tangents[(sp, h)])

        def surfaces(h: int, sp=s.sp) -> tuple:
            return held_surfaces(part, sp, h)

        succ: dict[str, np.ndarray] = {}
        # per direction delta: the least and the largest delta . d over the force region of s
        reach = reach_of(s) if not s.null_force else None
        for cname in cgraph.neighbors(s.name):
            c = states[cname]
            succ[cname] = _rule(part, model, s, c, reach, D, at, normals, by_surfaces_in(s.sp), slack, reach_of, made,
                                surfaces)
        model.successors[s.name] = succ
        if s.null_force:
            model.jam[s.name] = np.zeros(M, bool)
        else:
            model.jam[s.name] = _jam(part, states, s, reach, at, slack, task.friction)
            if exact:
                model.jam[s.name] |= wedge_jams(part, s, at, normals, surfaces, D)
        outward = bnormals.get(s.sp)
        ex = _leaving(s, outward, D, at, out_tol)
        if outward is not None and wide_tol > out_tol and (ex | model.jam[s.name]).all():
            ex = _leaving(s, outward, D, at, wide_tol)  # the module docstring: the axis gap
        model.exit[s.name] = ex
    return model


def held_normals(part: Partition, sp: int, h: int, q_s: np.ndarray) -> np.ndarray:
    """(m, n) the normals of hypothesis ``h`` at ``q_s`` (SP ``sp``'s configuration), one row per contact the SP
    holds (:meth:`~pfplan.pfstates.Partition.contacts_held`; all of ``h``'s but in six dofs)."""
    found = part.cs.normals_near(h, q_s)
    rows = part.contacts_held(sp, h)
    return found if rows is None else found[rows]


def held_tangents(part: Partition, sp: int, h: int, q_s: np.ndarray) -> np.ndarray | None:
    """(m, n) the generalized tangents of :func:`held_normals`'s rows, for the exact friction damper, in a task
    whose force regions are the exact friction cones (:func:`pfplan.exact_cones.exact_friction_cones`: friction
    and a turn below six dofs; issue 8); ``None`` elsewhere (the widened cone, exact with translations only), and
    where a contact's friction acts along two tangents (:func:`pfplan.exact_cones.tangents_near`)."""
    if not exact_friction_cones(part.task):
        return None
    found = tangents_near(part.cs, h, q_s)
    rows = part.contacts_held(sp, h)
    return found if rows is None or found is None else found[rows]


def held_surfaces(part: Partition, sp: int, h: int) -> tuple:
    """The surfaces of :func:`held_normals`'s rows."""
    surfaces, rows = part.cs.hypotheses[h].surfaces, part.contacts_held(sp, h)
    return surfaces if rows is None else tuple(surfaces[r] for r in rows)


def _leaving(s: PFState, outward: np.ndarray | None, D: np.ndarray, at, tol: float) -> np.ndarray:
    """(M,) the directions under which ``s`` may leave the workspace through a face of outward
    normals ``outward`` ((k, n); None: it touches none), a motion counting as leaving when it points
    out by more than the angle of sine ``tol``: ``delta`` in a null state, the damper motion of
    some hypothesis (``at(h).V``, and its widened cone's motion :attr:`~pfplan.damper_motion.DamperMotion.widened`
    where it has one) in a force state."""
    ex = np.zeros(len(D), bool)
    if outward is None:
        return ex
    if s.null_force:
        return np.any(D @ outward.T > tol, axis=1)
    for h in s.hypotheses:
        dh = at(h)
        for V in (dh.V,) if dh.widened is None else (dh.V, dh.widened):  # one contact on the exact cone: both
            ex |= np.any(V @ outward.T > tol * np.linalg.norm(V, axis=1, keepdims=True), axis=1)
    return ex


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
    ``-delta`` lies within ``atan(mu)`` of ``n'`` (under a turn below six dofs, in the cone of the
    rays ``N +- mu T``, as ``R_s``). Without friction it is the paper's ``-delta in R_s``. (The friction
    angle is not added a second time: ``R_s`` has it.)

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
          by_surfaces, slack, reach_of, made: dict, surfaces) -> np.ndarray:
    """Directions of ``D`` that may take ``s`` to ``c``; ``dampers(h)``, ``normals(h)`` and ``surfaces(h)`` give
    the damper motions, the normals and the surfaces of hypothesis ``h`` at a configuration of ``s`` (the
    surfaces: those of the normals' rows, :func:`held_surfaces`); ``reach_of(c)``
    the least and the largest ``delta . d`` over the region of force state ``c``; ``made``, a dict the
    caller keeps over all the pairs of states, what :func:`_making` found for each (SP, h, h2)."""
    M = len(D)
    fr = model.frontiers
    cs = part.cs
    if s.null_force:
        if c.sp != s.sp:  # null -> null across a frontier
            nrm = fr.normals.get((s.sp, c.sp))
            return (D @ nrm.T >= -TOL).any(axis=1) if nrm is not None else np.zeros(M, bool)
        # null -> force, same SP: pushing against a possible normal
        return reach_of(c)[0] <= TOL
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
                along = (dh.Vhat @ nrm.T >= -TOL).any(axis=1)
                rest = push & dh.moving & kept_in_c & along
                out |= dh.force_within(c.name, rc, slack, rest)
            continue
        # same SP, force -> force
        resting = ~dh.moving & (h in c_hyps)
        kept = dh.moving & kept_in_c  # contacts kept or some broken, force within reach of R_c
        out |= dh.force_within(c.name, rc, slack, resting | kept)
        todo = dh.moving & ~out
        for h2 in c.hypotheses:
            if not todo.any():
                break
            if h2 == h:
                continue
            key = (s.sp, h, h2)  # the same for every pair of states of the SP: found once
            if key not in made:
                made[key] = _making(cs, dh, h, h2, D, normals, by_surfaces, label_hyps, surfaces)
            geometric = made[key]
            if geometric is None:
                continue
            hit = dampers(h2).force_within(c.name, rc, slack, todo & geometric)
            out |= hit
            todo &= ~hit
    return out


def _making(cs, dh, h: int, h2: int, D: np.ndarray, normals, by_surfaces: dict, label_hyps: set,
            surfaces) -> np.ndarray | None:
    """For :func:`_rule`, same SP, force -> force: (M,) the directions whose damper motion ``dh`` of ``h``
    makes the contacts of ``h2`` on top of those it keeps (or, for two single surfaces, slides over the
    convex edge of their formation onto ``h2``); None when ``h2`` has no surfaces, or the two surfaces
    make no convex formation of the label. ``surfaces(h)``: the surfaces of ``normals(h)``'s rows."""
    surfaces2 = surfaces(h2)
    s2 = frozenset(surfaces2)
    if not s2:
        return None
    M = len(D)
    hyp_surfaces = frozenset(surfaces(h))
    if len(s2) == 1 and len(hyp_surfaces) == 1:
        # over a convex edge, from one surface onto the other of a formation in the label
        joint = by_surfaces.get(hyp_surfaces | s2)
        if joint is None or joint not in label_hyps or not cs.hypotheses[joint].convex:
            return None
        nq = normals(h2)[0]
        return (dh.V @ nq < -TOL) & (D @ nq <= TOL)
    geometric = np.zeros(M, bool)
    for kept, js in dh.by_kept.items():  # a contact is made on top of those kept
        if not kept < s2:
            continue
        made = normals(h2)[[i for i, k in enumerate(surfaces2) if k not in kept]]
        geometric[js] = (dh.V[js] @ made.T < -TOL).any(axis=1)
    return geometric
