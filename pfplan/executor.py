"""The executor (DESIGN.md §7): identify the PF-state, apply its operator, watch, replan.

Pure: it takes measurements and returns decisions; ``models/`` turns decisions into
controller commands. At every decision it

1. classifies the measured configuration and generalized force with the planner's own
   state space (:meth:`pfplan.state_space.StateSpace.classify`; a new state must be seen
   ``confirm`` times in a row, so a single noisy sample does not switch the operator; an
   observation it calls impossible is moved by at most 5% of U to the nearest state, or,
   pressed, back along its force by at most 0.8 mm, or its turn back by at most 3 U: contact
   compliance; a pressed reading that no state holds is the goal when every pair of surfaces
   that explains it touches the goal parts, asked at those turns and along the force);
2. in a goal state ends with ``success`` on a firm reading (``GOAL_FORCE`` times U_M;
   until then the last command goes on); in a SOLGraph state applies the central
   direction of that state's operator set, its turn guarded: with a rotational dof, when the
   measured turn lies outside the goal's turn range (:func:`goal_turn_range`) and the
   direction turns it further out, the turn is reversed (else left compliant, zeroed) where
   the model has that neither jam nor leave the workspace (rotation first: a peg tilted past
   c/mu wedges, or pressed at the bottom turns further than the rigid parts allow and no
   state holds it); in a state outside SOLGraph replans from it (``replan failed`` when no
   plan exists from there);
3. watches for loops (DESIGN.md §5.5): when a state is entered more than the task's
   ``control.loop_limit`` times, the states entered since its previous entry are a loop
   met at run time; it re-plans from there with every direction that may lead from one
   of those states to another forbidden (else only their operator sets, else only the set
   of the state where it closed), together with
   what its earlier escapes forbade (the paper's "different strategy"), the new plan's
   operators replacing the old ones, and goes on. A loop that shares a state with one
   escaped before (re-planning did not end it) gets one command for all its states
   instead: the command under which the run first entered one of them (else the most
   goal-ward of their commands), one that jams or leaves the workspace in none of them,
   so the part keeps moving one way through states the sensors cannot tell apart; so does a
   loop from which no re-plan exists. ``loop limit`` ends the run only when neither a plan
   nor such a command exists, or when ``MAX_ESCAPES`` escapes did not end the looping. The
   run-time plans are kept (:class:`ReplanMemo`, shared by the trials of a campaign); and
4. ends with ``jam`` when a non-goal state holds while the measured pose stays still for
   ``control.jam_time``.

A run that ends without an outcome has timed out; the trial runner says so.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pfplan.control_specs import specs_for
from pfplan.errors import NoPlanError
from pfplan.loops import ways_into, with_forbidden
from pfplan.outcomes import Outcome
from pfplan.pipeline import Analysis, solve
from pfplan.plan_model import ControlSpecs, ModeSpec, Plan
from pfplan.goal_distance import goal_directions
from pfplan.planner import Solution
from pfplan.stillness import StillWatch

#: fractions of U by which an impossible observation's pose is moved to find a state
SNAP = (0.02, 0.05)
#: distances (m, scaled) by which a pressed impossible observation is moved back along its force
COMPLIANCE = (5e-5, 1e-4, 2e-4, 3e-4, 4.5e-4, 6e-4, 8e-4)
#: fractions of U by which a pressed impossible observation's turn (each rotational dof) is moved back
TURN_COMPLIANCE = (0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0)
#: fractions of U by which a pressed impossible observation's turn is moved back for the goal allowance
#: (:meth:`Executor._pressed_into_goal`); (0.0,) asks it at the measured pose only, which lost more
#: true goals than it spared false ones (BENCHMARKS.md, "Success after the reliability fixes")
GOAL_TURN = (0.0,) + TURN_COMPLIANCE
#: a goal state is success on a reading of at least GOAL_FORCE * U_M
GOAL_FORCE = 2.0
#: loops escaped by re-planning in one run before ``loop limit`` ends it
MAX_ESCAPES = 5
#: guard the commanded turn by the goal's turn range (:meth:`Executor._command`, :func:`goal_turn_range`)
TURN_GUARD = True


def goal_turn_range(an: Analysis):
    """``(dofs, lo, hi)``: the rotational dofs and, per dof, the range of turns (rad) of the sampled
    configurations of the hypotheses that touch every goal part, narrowed to the goal region where
    it bounds that dof; ``None`` without a rotational dof or without such a hypothesis.

    A part measured outside this range (by more than U) cannot be at the goal, and a tilt past it is
    what wedges a peg in its hole (Whitney: beyond c/mu); commanding the turn further out only loads
    the contacts (peg_tilt_3dof, BENCHMARKS.md)."""
    task, cs = an.task, an.cs
    rot = np.flatnonzero(task.rotational)
    if not len(rot) or not task.goal.contacts:
        return None
    need = set(task.goal.contacts)
    pts = [h.points for h in cs.hypotheses if h.surfaces and need <= set(h.parts) and len(h.points)]
    if not pts:
        return None
    P = np.concatenate(pts)[:, rot]
    lo, hi = P.min(axis=0), P.max(axis=0)
    if task.goal.region is not None:
        region = np.asarray(task.goal.region, dtype=float)
        lo, hi = np.maximum(lo, region[rot, 0]), np.minimum(hi, region[rot, 1])
    return rot, lo, hi


@dataclass(frozen=True)
class Decision:
    """What to do now."""

    state: str | None  #: the PF-state the executor believes it is in
    spec: ModeSpec | None  #: the control spec of the operator to apply (None: keep the last; stop before any)
    direction: np.ndarray | None  #: its central direction (scaled)
    outcome: Outcome | None = None  #: set when the run is over


@dataclass
class Operators:
    """Central directions and specs of the operators the executor may apply."""

    central: dict[str, np.ndarray]
    specs: dict[str, ControlSpecs]
    masks: dict[str, np.ndarray] = field(default_factory=dict)  #: the sets, over the candidate directions
    #: run-time plans already made, shared by every copy (the trials of one campaign): a plan from
    #: a state depends only on the analysis, the state and the directions forbidden, so a replan
    #: met again in a later trial is looked up, not planned afresh (minutes on the mesh task)
    plan_memo: "ReplanMemo" = field(default_factory=lambda: ReplanMemo(), repr=False, compare=False)

    @classmethod
    def from_solution(cls, an: Analysis, sol: Solution) -> "Operators":
        part = an.partition
        central = {s: op.central for s, op in sol.operators.items()}
        specs = {s: ControlSpecs.from_dict(specs_for(part, part.state(s), op.central))
                 for s, op in sol.operators.items()}
        masks = {s: op.mask.copy() for s, op in sol.operators.items()}
        return cls(central=central, specs=specs, masks=masks)

    @classmethod
    def from_plan(cls, an: Analysis, plan: Plan) -> "Operators":
        """The operators of a plan read from a file (its sets mapped onto the candidate
        directions of ``an``, the partition it was made on)."""
        ops = plan.solution.operators
        central = {s: np.asarray(o.central, float) for s, o in ops.items()}
        specs = {s: o.specs for s, o in ops.items()}
        dirs = an.partition.dirs
        masks = {}
        for s, o in ops.items():
            m = np.zeros(len(dirs), bool)
            if o.directions:
                m[dirs.nearest(np.asarray(o.directions, float))] = True
            masks[s] = m
        return cls(central=central, specs=specs, masks=masks)

    def copy(self) -> "Operators":
        """An independent copy (a trial's replans must not leak into the next trial); the memo of
        run-time plans is shared."""
        return Operators(dict(self.central), dict(self.specs), dict(self.masks), self.plan_memo)

    def merge(self, other: "Operators") -> None:
        """Add the operators of states this plan does not cover; keep its own.

        The result stays sound: the old plan is closed under its operators (its states lead
        only to its states and to goals), so a new state's way to the goal through an old
        state continues on the old plan.
        """
        for s in other.central:
            if s not in self.central:
                self.central[s] = other.central[s]
                self.specs[s] = other.specs[s]
                if s in other.masks:
                    self.masks[s] = other.masks[s]

    def override(self, other: "Operators") -> None:
        """Take the operators of ``other`` for every state it covers (a plan that escapes a
        loop: closed under its own operators, so it stays sound where it replaces ours)."""
        self.central.update(other.central)
        self.specs.update(other.specs)
        self.masks.update(other.masks)


class ReplanMemo:
    """The run-time plans of a campaign: :func:`pfplan.pipeline.solve` from a state with some
    directions forbidden, as operators, or the :class:`NoPlanError` it raised (the same
    arguments give the same plan: the planner is deterministic)."""

    def __init__(self) -> None:
        self._plans: dict[tuple, "Operators | NoPlanError"] = {}

    def __len__(self) -> int:
        return len(self._plans)

    def operators(self, an: Analysis, name: str, forbid: dict[str, np.ndarray] | None = None) -> "Operators":
        """The operators of the plan from ``name`` with ``forbid``; raises its NoPlanError."""
        key = (name, tuple(sorted((s, np.asarray(m, bool).tobytes()) for s, m in (forbid or {}).items())))
        if key not in self._plans:
            try:
                self._plans[key] = Operators.from_solution(an, solve(an, name, forbid=forbid))
            except NoPlanError as exc:
                self._plans[key] = exc
        found = self._plans[key]
        if isinstance(found, NoPlanError):
            raise found
        return found.copy()


class Executor:
    """Run-time identification and operator choice for one trial.

    Parameters
    ----------
    an : the task's analysis (the same partition the plan was made on).
    ops : the operators of the plan.
    mode : ``damping``, ``stiffness`` or ``hybrid``: which spec to return.
    confirm : consecutive identical classifications needed to switch state.
    """

    def __init__(self, an: Analysis, ops: Operators, mode: str, confirm: int = 2):
        self.an = an
        self.ops = ops
        self.mode = mode
        self.confirm = confirm
        self.goals = an.space.goal_states()
        c = an.task.control
        self.loop_limit = c.loop_limit
        self.state: str | None = None
        self._candidate: str | None = None
        self._seen = 0
        self.visits: dict[str, int] = {}  #: entries per state since the last loop escape
        self.sequence: list[tuple[float, str]] = []  #: (time, state) at each switch
        self._came_with: list[np.ndarray | None] = []  #: per switch, the command it was made under
        self.replans = 0
        self.escapes: list[list[str]] = []  #: the loops escaped by re-planning, as met
        self._since = 0  #: index in ``sequence`` where the visit counts start
        self._forbidden: dict[str, np.ndarray] = {}  #: directions forbidden by the escapes so far
        self.outcome: Outcome | None = None
        # stillness in scaled coordinates, so a turn counts as its arc (DESIGN.md §2)
        self._still = StillWatch(tol=0.02 * float(np.min(an.cs.U * an.cs.scales)), duration=c.jam_time,
                                 scales=an.cs.scales)
        self._goalward: dict[str, np.ndarray] | None = None
        self._turn_range = goal_turn_range(an)
        self._guarded: dict[tuple, tuple | None] = {}  #: (state, dofs turned back) -> guarded command

    def decide(self, t: float, q_hat: np.ndarray, f_hat: np.ndarray) -> Decision:
        """One decision from the measured configuration (dof units) and force (scaled, N)."""
        if self.outcome is not None:
            return Decision(self.state, None, None, self.outcome)
        s = self._classify(q_hat, f_hat)
        name = s.name if s is not None else None
        if name is not None and name != self.state:
            self._seen = self._seen + 1 if name == self._candidate else 1
            self._candidate = name
            if self._seen >= self.confirm or self.state is None:
                self._enter(t, name)
        elif name == self.state:
            self._candidate, self._seen = None, 0
        if self.state is None:  # nothing identified yet (outside the uncertain contact subspace)
            return Decision(None, None, None)
        if self.state in self.goals:
            if self._goal_reached(f_hat):
                return self._end(Outcome.SUCCESS)
            return Decision(self.state, None, None)  # keep pushing until the reading is firm
        if self.outcome is not None:
            return Decision(self.state, None, None, self.outcome)
        self._watch_jam(t, q_hat)
        if self.outcome is not None:
            return Decision(self.state, None, None, self.outcome)
        return self._command(self.state, q_hat)

    def _command(self, name: str, q_hat: np.ndarray) -> Decision:
        """The operator of ``name``, its turn guarded (:data:`TURN_GUARD`): with the measured turn
        outside the goal's turn range, a command that turns it further out is applied with that
        turn reversed (rotation first, back towards the range), else without it (the turn left
        compliant), provided the planner's model has that direction neither jam nor leave the
        workspace in ``name``; else as planned."""
        d = self.ops.central[name]
        if self._turn_range is None or not TURN_GUARD:
            return Decision(name, self.ops.specs[name].of(self.mode), d)
        rot, lo, hi = self._turn_range
        turn, q = d[rot], q_hat[rot]
        away = ((q < lo) & (turn < 0)) | ((q > hi) & (turn > 0))
        if not away.any():
            return Decision(name, self.ops.specs[name].of(self.mode), d)
        key = (name, away.tobytes())
        if key not in self._guarded:
            self._guarded[key] = self._turned_back(name, d, rot[away])
        guarded = self._guarded[key]
        if guarded is None:
            return Decision(name, self.ops.specs[name].of(self.mode), d)
        return Decision(name, guarded[1].of(self.mode), guarded[0])

    def _turned_back(self, name: str, d: np.ndarray, dofs: np.ndarray):
        """``(direction, specs)``: ``d`` with its turn along ``dofs`` reversed, else zeroed; the first
        the planner's model neither jams nor leaves the workspace with in ``name``; None if neither."""
        part, space = self.an.partition, self.an.space
        bad = space.bad(name)
        for factor in (-1.0, 0.0):
            g = d.copy()
            g[dofs] *= factor
            norm = float(np.linalg.norm(g))
            if norm < 1e-9:
                continue
            g = g / norm
            if bad[int(part.dirs.nearest(g)[0])]:
                continue
            return g, ControlSpecs.from_dict(specs_for(part, part.state(name), g))
        return None

    def _classify(self, q_hat: np.ndarray, f_hat: np.ndarray):
        """The planner's classification, allowing for contact compliance.

        An impossible observation is snapped to the nearest state within ``SNAP`` of U along
        each axis (compliance puts the measured pose a few micrometres outside the box the
        plan was made for); pressed (``|f| > U_M``), it is also moved back along the measured
        reaction force by up to ``COMPLIANCE`` (a vertex pressed on a face sinks into it:
        about 0.5 mm under 5 N in the simulated contact, far more than U on a tight slot).
        """
        space = self.an.space
        s = space.classify(q_hat, f_hat)
        if s is not None:
            return s
        U = self.an.cs.U
        s = _classify_stepped(space, q_hat, f_hat, U, SNAP, range(len(U)))
        if s is not None:
            return s
        mag = float(np.linalg.norm(f_hat))
        if mag > self.an.task.uncertainty.force_magnitude:
            out = f_hat / mag / self.an.cs.scales  # the reaction's direction, in dof units
            for depth in COMPLIANCE:
                s = space.classify(q_hat + depth * out, f_hat)
                if s is not None:
                    return s
            # a pressed part tilts by the sinking of its contacts over their lever (a few mm): its
            # measured turn can lie beyond what the rigid parts allow by more than U, though the
            # pose moved back along the force barely turns; try the turn moved back alone
            rotational = np.flatnonzero(self.an.task.rotational)
            s = _classify_stepped(space, q_hat, f_hat, U, TURN_COMPLIANCE, rotational)
            if s is not None:
                return s
            # a turn moved back by 2-3 U also makes a peg wedged short of the bottom on its rim and
            # shoulder read as pressed into the goal (peg_tilt_3dof damping trials 21, 65, 68, 79,
            # 84: "goal not confirmed"), but it finds the true goal more often than that (13 of the
            # 18 runs that ended on such a claim in damping trials 0-99), and no limit on the turn
            # tells them apart
            if len(rotational):
                turned = [q_hat] if 0.0 in GOAL_TURN else []
                for frac in (f for f in GOAL_TURN if f > 0):
                    for i in rotational:
                        for sign in (-1.0, 1.0):
                            dq = np.zeros(len(U))
                            dq[i] = sign * frac * U[i]
                            turned.append(q_hat + dq)
                for q in turned:
                    s = self._pressed_into_goal(q, f_hat)
                    if s is not None:
                        return s
                # a part pressed into a corner of the goal sinks into both faces: its measured pose can
                # lie outside every SP (peg_tilt_3dof damping trial 56: 0.06 mm past the box in x, in
                # the bottom's corner with the shoulder); ask the goal allowance along the force too
                for depth in COMPLIANCE:
                    s = self._pressed_into_goal(q_hat + depth * out, f_hat)
                    if s is not None:
                        return s
        return None

    def _pressed_into_goal(self, q_hat: np.ndarray, f_hat: np.ndarray):
        """The goal force state of the SP of ``q_hat`` nearest to the reading, when a reading that no
        state holds is explained only by contacts that touch every goal part; else ``None``.

        With a rotational dof a part seated in a corner of the goal (a vertex or a face flush on two
        faces at once: a formation of zero measure in the turn, which the sampled contact space
        misses) presses with a force in the cone of two surfaces' normals that no hypothesis has. The
        reading is explained by a pair (or one) of the surfaces of the SP's label whose normals at
        ``q_hat``, widened by ``U_phi`` and the friction angle, span it; when every such explanation
        touches all the goal parts, the part is at the goal whichever it is. Tasks with a goal region
        are left alone (the region is a property of configurations, not of contacts)."""
        task = self.an.task
        if task.goal.region is not None or not task.goal.contacts:
            return None
        part, cs = self.an.partition, self.an.cs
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

    def _enter(self, t: float, name: str) -> None:
        self.state = name
        self._candidate, self._seen = None, 0
        self._still.reset()
        before = self.sequence[-1][1] if self.sequence else None
        self._came_with.append(self.ops.central.get(before) if before is not None else None)
        self.sequence.append((t, name))
        self.visits[name] = self.visits.get(name, 0) + 1
        if name not in self.goals and self.visits[name] > self.loop_limit:
            self._escape(name)
            return
        if name not in self.goals and name not in self.ops.specs:
            self._replan(name)

    def loop_at(self, name: str) -> list[str]:
        """The states entered since the previous entry of ``name`` (the loop just closed)."""
        seq = [s for _, s in self.sequence[self._since:]]
        prev = len(seq) - 2 - seq[-2::-1].index(name) if name in seq[:-1] else 0
        return list(dict.fromkeys(seq[prev:]))

    def _escape(self, name: str) -> None:
        """A loop met at run time: re-plan from ``name`` with its states' sets forbidden."""
        loop = self.loop_at(name)
        if len(self.escapes) >= MAX_ESCAPES:
            self.outcome = Outcome.LOOP_LIMIT
            return
        again = any(set(loop) & set(earlier) for earlier in self.escapes)
        self.escapes.append(loop)
        self.replans += 1
        if again and self._command_alike(loop):
            self._count_visits_from(name)
            return
        # the sets of earlier escapes stay forbidden, so each escape is a new strategy; first
        # try without every way from one loop state to another, then without the loop's sets,
        # last without the set of the state where it closed
        sets = with_forbidden(self._forbidden, {s: self.ops.masks[s] for s in loop if s in self.ops.masks})
        ways_back = with_forbidden(sets, {s: ways_into(self.an.space, s, loop) for s in loop})
        here = with_forbidden(self._forbidden, {s: self.ops.masks[s] for s in (name,) if s in self.ops.masks})
        new = None
        for forbid in (ways_back, sets, here):
            try:
                new = self.ops.plan_memo.operators(self.an, name, forbid)
                break
            except NoPlanError:
                continue
        if new is None:
            # no other strategy exists from here: command the loop's states alike, as for a
            # loop met again, before giving up
            if self._command_alike(loop):
                self._count_visits_from(name)
            else:
                self.outcome = Outcome.LOOP_LIMIT
            return
        self._forbidden = forbid
        self.ops.override(new)
        self._count_visits_from(name)

    def _count_visits_from(self, name: str) -> None:
        """After an escape: count loop visits afresh from this entry of ``name``."""
        self.visits = {name: 1}
        self._since = len(self.sequence) - 1

    def _command_alike(self, loop: list[str]) -> bool:
        """A loop met again after re-planning: command its states alike (the strategy that
        keeps the part moving one way through a region whose states the sensors cannot tell
        apart, e.g. a rim either side of a slot within U). The direction is the command under
        which the run first entered a state of the loop (the part keeps its way), else the one among
        the loop states' commands and goal directions nearest the goal directions of all of
        them (the worst cosine); it must jam or leave the workspace in none of them.
        ``False`` when no such direction exists."""
        space, part = self.an.space, self.an.partition
        if self._goalward is None:
            self._goalward = goal_directions(space, self.goals)
        states = [s for s in loop if s not in self.goals]
        aims = [self._goalward[s] for s in states if s in self._goalward]
        if len(states) < 2 or not aims:
            return False

        def safe(d: np.ndarray) -> bool:
            j = int(part.dirs.nearest(d)[0])
            return not any(space.bad(s)[j] for s in states)

        entry = self._entry_command(set(loop))
        if entry is not None and safe(entry):
            best = entry
        else:
            candidates = [d for d in [self.ops.central[s] for s in states if s in self.ops.central] + aims if safe(d)]
            if not candidates:
                return False
            best = max(candidates, key=lambda d: min(float(d @ a) for a in aims))
        mask = np.zeros(len(part.dirs), bool)
        mask[part.dirs.nearest(best)] = True
        for s in states:
            self.ops.central[s] = best
            self.ops.specs[s] = ControlSpecs.from_dict(specs_for(part, part.state(s), best))
            self.ops.masks[s] = mask.copy()
        return True

    def _entry_command(self, loop: set[str]) -> np.ndarray | None:
        """The command under which the run first entered a state of ``loop``: the way the part
        was moving when it came into the loop's region, before any looping there."""
        first = next(k for k, (_, s) in enumerate(self.sequence) if s in loop)
        return self._came_with[first]

    def _replan(self, name: str) -> None:
        self.replans += 1
        try:
            new = self.ops.plan_memo.operators(self.an, name)
        except NoPlanError:
            self.outcome = Outcome.REPLAN_FAILED
            return
        self.ops.merge(new)

    def _goal_reached(self, f_hat: np.ndarray) -> bool:
        """A goal state is success only on a firm reading, ``|f| >= GOAL_FORCE * U_M``: just
        above U_M the F/T bias can turn a light reading's direction past U_phi (a part sliding
        along a wall then reads as pressed into the goal corner), and success is the one
        decision that cannot be taken back."""
        return float(np.linalg.norm(f_hat)) >= GOAL_FORCE * self.an.task.uncertainty.force_magnitude

    def _watch_jam(self, t: float, q_hat: np.ndarray) -> None:
        s = self.an.space.state(self.state)
        if s.null_force:
            self._still.reset()
        elif self._still.update(t, q_hat):
            self.outcome = Outcome.JAM

    def _end(self, outcome: Outcome) -> Decision:
        self.outcome = outcome
        return Decision(self.state, None, None, outcome)


def _classify_stepped(space, q_hat: np.ndarray, f_hat: np.ndarray, U: np.ndarray, fracs, dofs):
    """The first state ``space`` classifies with ``q_hat`` stepped by ``-/+ frac * U`` along one of
    ``dofs`` (fractions first, then dofs, then the minus side), or None."""
    for frac in fracs:
        for i in dofs:
            for sign in (-1.0, 1.0):
                dq = np.zeros(len(U))
                dq[i] = sign * frac * U[i]
                s = space.classify(q_hat + dq, f_hat)
                if s is not None:
                    return s
    return None
