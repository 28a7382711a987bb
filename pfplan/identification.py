"""Run-time identification (DESIGN.md §7): the PF-state of a measured configuration and force.

:func:`classify_reading` is the planner's own classification
(:meth:`pfplan.state_space.StateSpace.classify`), allowing for the compliance of the contacts: an
observation it calls impossible is moved by at most 5% of U to the nearest state, or, pressed, back
along its force by at most 0.8 mm, or its turn back by at most 3 U; a pressed reading that no state
holds is the goal when every pair of surfaces that explains it touches the goal parts
(:func:`pressed_into_goal`), asked at those turns and along the force. In six dofs a pressed reading that a
state holds is also asked back along its force by the contacts' give (:func:`sunk_state`): where that grows the
SP's label, the part may be pressing into contacts the rigid box just misses, and the grown SP's state is taken; with
translations only, a reading in a goal state is asked so too (:func:`sunk_goal`), and a grown label's state that is no
goal is taken; with a turn below six dofs, a pressed reading in a goal state is asked by up to ``GOAL_SINK`` and the
grown SP's state taken (:func:`sunk_state`).
"""

from __future__ import annotations

import numpy as np

from pfplan.pipeline import Analysis
from pfplan.six_dof_turns import is_six_dof

#: fractions of U by which an impossible observation's pose is moved to find a state
SNAP = (0.02, 0.05)
#: distances (m, scaled) by which a pressed impossible observation is moved back along its force
COMPLIANCE = (5e-5, 1e-4, 2e-4, 3e-4, 4.5e-4, 6e-4, 8e-4)
#: fractions of U by which a pressed impossible observation's turn (each rotational dof) is moved back
TURN_COMPLIANCE = (0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0)
#: fractions of U by which a pressed impossible observation's turn is moved back for the goal allowance
#: (:func:`pressed_into_goal`); (0.0,) asks it at the measured pose only, which lost more
#: true goals than it spared false ones (BENCHMARKS.md, "Success after the reliability fixes")
GOAL_TURN = (0.0,) + TURN_COMPLIANCE
#: distances (m, scaled) by which a pressed reading's pose is moved back along its force to find the SP the
#: contacts' give hides (:func:`sunk_state`; six dofs): a face pressed on a face with 4-5 N sinks 0.03-0.06 mm
SINK = (2.5e-5, 5e-5, 1e-4)
#: the same for a pressed reading in a goal state with a turn below six dofs (:func:`classify_reading`): a rim's corner
#: pressed into the peg's face with 3 N sinks up to 0.2 mm (peg-rz-007 of the rotating family of seed 2, trial 8)
GOAL_SINK = SINK + (2e-4,)


def classify_reading(an: Analysis, q_hat: np.ndarray, f_hat: np.ndarray):
    """The planner's classification, allowing for contact compliance.

    An impossible observation is snapped to the nearest state within ``SNAP`` of U along
    each axis (compliance puts the measured pose a few micrometres outside the box the
    plan was made for); pressed (``|f| > U_M``), it is also moved back along the measured
    reaction force by up to ``COMPLIANCE`` (a vertex pressed on a face sinks into it:
    about 0.5 mm under 5 N in the simulated contact, far more than U on a tight slot).
    """
    space = an.space
    s = space.classify(q_hat, f_hat)
    if s is not None:
        if not s.null_force and is_six_dof(an):
            return sunk_state(an, s, q_hat, f_hat) or s
        if s.goal and not any(an.task.rotational):
            return sunk_goal(an, s, q_hat, f_hat) or s
        if s.goal and not s.null_force:
            # with a turn: a peg pressed on a rim's corner 0.1-0.2 mm into its face, its box just missing that corner,
            # read as on the bottom, and success was claimed (peg-rz-007 of the rotating family of seed 2, trial 8 in
            # stiffness and hybrid: "goal not confirmed"; BENCHMARKS.md, "A goal reading asked back along its force")
            return sunk_state(an, s, q_hat, f_hat, GOAL_SINK) or s
        return s
    U = an.cs.U
    s = _classify_stepped(an, q_hat, f_hat, U, SNAP, range(len(U)))
    if s is not None:
        return s
    mag = float(np.linalg.norm(f_hat))
    if mag > an.task.uncertainty.force_magnitude:
        along = _along_force(an, q_hat, f_hat, COMPLIANCE)
        an.partition.cs.keep_labels(along)
        for q in along:
            s = space.classify(q, f_hat)
            if s is not None:
                return s
        # a pressed part tilts by the sinking of its contacts over their lever (a few mm): its
        # measured turn can lie beyond what the rigid parts allow by more than U, though the
        # pose moved back along the force barely turns; try the turn moved back alone
        rotational = np.flatnonzero(an.task.rotational)
        s = _classify_stepped(an, q_hat, f_hat, U, TURN_COMPLIANCE, rotational)
        if s is not None:
            return s
        # a turn moved back by 2-3 U also makes a peg wedged short of the bottom on its rim and
        # shoulder read as pressed into the goal (peg_tilt_3dof damping trials 21, 65, 68, 79,
        # 84: "goal not confirmed"), but it finds the true goal more often than that (13 of the
        # 18 runs that ended on such a claim in damping trials 0-99), and no limit on the turn
        # tells them apart
        if len(rotational):
            # the turns one fraction after another (labelled a fraction at a time, as in _classify_stepped)
            groups = [[q_hat]] if 0.0 in GOAL_TURN else []
            groups += [list(_stepped(q_hat, U, (f,), rotational)) for f in GOAL_TURN if f > 0]
            # a part pressed into a corner of the goal sinks into both faces: its measured pose can
            # lie outside every SP (peg_tilt_3dof damping trial 56: 0.06 mm past the box in x, in
            # the bottom's corner with the shoulder); ask the goal allowance along the force too
            groups.append(along)
            labelled = an.task.goal.region is None and an.task.goal.contacts  # else pressed_into_goal asks no label
            for group in groups:
                if labelled:
                    an.partition.cs.keep_labels(group)
                for q in group:
                    s = pressed_into_goal(an, q, f_hat)
                    if s is not None:
                        return s
    return None


def sunk_state(an: Analysis, s, q_hat: np.ndarray, f_hat: np.ndarray, sink: tuple = SINK):
    """The state of a pressed reading (force state ``s`` at ``q_hat``; six dofs, or a goal state with a turn) in the
    SP its pose meets once moved back along the measured reaction by up to ``sink``, when that SP's label holds every hypothesis of
    ``s``'s SP and more; else ``None``.

    A pressed part sinks into its contacts, so its rigid pose lies back along the reaction; with the measured
    pose near the edge of the uncertainty (an offset of 0.9 U) the box ``q_hat +- U`` then just misses the
    contacts the part presses into. The slices' labels make that worse under a turn: they ask the box's turns
    only at the rotation lattice's slices inside it (:mod:`pfplan.on_demand.rotation_slices`), and a peg
    tilted by one lattice step stands its corner 0.1 mm higher over a floor. On square-peg-006 of the
    six-dof family (seed 1, damping trial 12) the peg lay on the floor with the measured pose 0.46 mm low,
    and its readings straight up fitted the four walls' SP (``abcdABCD_5``: their friction holds a push up)
    at one decision and the floor's goal state the next, 25 um higher; the executor switched every 10-30 ms
    until the loop limit. The smallest give that grows the label is taken, and only a growth: a hypothesis
    the rigid box holds is never dropped."""
    part = an.partition
    held = set(part.sps[s.sp].hypotheses)
    poses = _along_force(an, q_hat, f_hat, sink)
    part.cs.keep_labels(poses)
    for q in poses:
        t = an.space.classify(q, f_hat)
        if t is not None and t.sp != s.sp and held < set(part.sps[t.sp].hypotheses):
            return t
    return None


def sunk_goal(an: Analysis, s, q_hat: np.ndarray, f_hat: np.ndarray):
    """Translations only: for a reading in goal state ``s``, the state of the pose moved back along the measured
    reaction by up to ``SINK`` where the label there holds every hypothesis of ``s``'s SP and more, when that state
    is not a goal; else ``None``. A part pressed on a rim sinks into it, and with the true pose within the contacts'
    give of the edge of the uncertainty its box just misses the rim: slot-025 of the seed-2 family, hybrid trial 12,
    the peg on the left rim measured 3.39 mm low (U = 3.38 mm, 50-80 um of give under 6.7-9.5 N), read as the
    bottom's ``bfF``, whose label drops the rim 14 um short; moved back along the reaction its label is ``abf``
    (rim or bottom), and no goal."""
    part = an.partition
    held = part.sps[s.sp].label
    for q in _along_force(an, q_hat, f_hat, SINK):
        label = part.label_of(q)
        if label != held and label & held == held:
            t = an.space.classify(q, f_hat)
            if t is not None and not t.goal:
                return t
    return None


def pressed_into_goal(an: Analysis, q_hat: np.ndarray, f_hat: np.ndarray):
    """The goal force state of the SP of ``q_hat`` nearest to the reading, when a reading that no
    state holds is explained only by contacts that touch every goal part; else ``None``.

    With a rotational dof a part seated in a corner of the goal (a vertex or a face flush on two
    faces at once: a formation of zero measure in the turn, which the sampled contact space
    misses) presses with a force in the cone of two surfaces' normals that no hypothesis has. The
    reading is explained by a pair (or one) of the surfaces of the SP's label whose normals at
    ``q_hat``, widened by ``U_phi`` and the friction angle, span it; when every such explanation
    touches all the goal parts, the part is at the goal whichever it is. Tasks with a goal region
    are left alone (the region is a property of configurations, not of contacts)."""
    task = an.task
    if task.goal.region is not None or not task.goal.contacts:
        return None
    part, cs = an.partition, an.cs
    sp = part.sp_of(q_hat)
    if sp is None:
        return None
    goals = [s for s in part.states if s.sp == sp and s.goal and not s.null_force]
    if not goals:
        return None
    from pfplan.cones import angle_to_cone

    d = f_hat / np.linalg.norm(f_hat)
    widen = task.uncertainty.force_angle + float(np.arctan(task.friction))
    surfaces = [h for h in part.sps[sp].hypotheses if len(cs.hypotheses[h].surfaces) == 1]
    normals = {h: cs.normals_near(h, q_hat)[0] for h in surfaces}
    need = set(task.goal.contacts)
    explained = []
    for k, h1 in enumerate(surfaces):
        for h2 in surfaces[k:]:
            G = np.stack([normals[h1], normals[h2]]) if h2 != h1 else normals[h1][None]
            if float(angle_to_cone(d[None], G)[0]) <= widen:
                explained.append(cs.hypotheses[h1].parts | cs.hypotheses[h2].parts)
    if not explained or not all(need <= set(parts) for parts in explained):
        return None
    D = part.dirs.vectors
    return max(goals, key=lambda s: float(np.max(D[s.directions] @ d)))


def _along_force(an: Analysis, q_hat: np.ndarray, f_hat: np.ndarray, depths) -> list[np.ndarray]:
    """``q_hat`` moved back along the measured reaction ``f_hat`` by each of ``depths`` (scaled), in dof units."""
    out = f_hat / float(np.linalg.norm(f_hat)) / an.cs.scales  # the reaction's direction, in dof units
    return [q_hat + depth * out for depth in depths]


def _stepped(q_hat: np.ndarray, U: np.ndarray, fracs, dofs):
    """``q_hat`` stepped by ``-/+ frac * U`` along one of ``dofs`` (fractions first, then dofs, then
    the minus side), one pose after another."""
    for frac in fracs:
        for i in dofs:
            for sign in (-1.0, 1.0):
                dq = np.zeros(len(U))
                dq[i] = sign * frac * U[i]
                yield q_hat + dq


def _classify_stepped(an: Analysis, q_hat: np.ndarray, f_hat: np.ndarray, U: np.ndarray, fracs, dofs):
    """The first state ``an.space`` classifies at a pose of :func:`_stepped`, or None. The labels of one
    fraction's poses are computed at once before they are asked, where the contact space does that faster
    (:meth:`~pfplan.contact_space.ContactSpace.keep_labels`: six dofs), and a fraction's only once the poses
    of the smaller ones held no state: the same poses are asked in the same order, but those past the first
    state found are not labelled (six dofs: the rotation slices of turns never asked are not built)."""
    for frac in fracs:
        poses = list(_stepped(q_hat, U, (frac,), dofs))
        if not poses:
            return None
        an.partition.cs.keep_labels(poses)
        for q in poses:
            s = an.space.classify(q, f_hat)
            if s is not None:
                return s
    return None
