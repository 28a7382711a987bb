"""The executor (DESIGN.md §7): identify the PF-state, apply its operator, watch, replan.

Pure: it takes measurements and returns decisions; ``models/`` turns decisions into
controller commands. At every decision it

1. classifies the measured configuration and generalized force (:mod:`pfplan.identification`)
   with the planner's own state space (:meth:`pfplan.state_space.StateSpace.classify`; a new
   state must be seen ``confirm`` times in a row, so a single noisy sample does not switch the
   operator, or ``STALE`` readings in a row must name states other than the held one with the part moved
   more than U from where one last named it, the last one's then entered, so a part crossing thin states
   faster than they can be named twice does not keep a stale one (fewer than six dofs); an
   observation it calls impossible is moved by at most 5% of U to the nearest state, or,
   pressed, back along its force by at most 0.8 mm, or its turn back by at most 3 U: contact
   compliance; a pressed reading that no state holds is the goal when every pair of surfaces
   that explains it touches the goal parts, asked at those turns and along the force);
2. in a goal state ends with ``success`` on a firm reading (``GOAL_FORCE`` times U_M) taken
   while the part rests on the state's contacts (since the last decision it has moved into none
   of its hypotheses' contacts faster than ``goal_claim.SETTLED_SPEED`` times the commanded speed: a part
   still sliding down a wall, its reading turned by the contact's compliance, is not yet on the
   bottom it seems to press); until then the last command goes on (six dofs, and with a turn below six dofs
   in damping and stiffness: the state presses
   straight onto the goal parts and the reading must be taken once that press has acted for
   ``PRESS_TIME``, in hybrid with its force loop no longer driving the part into the goal parts,
   :mod:`pfplan.goal_claim`; so does a state that may be at the goal once it has held ``control.jam_time``); in a
   SOLGraph state applies the central direction of that state's operator set, its turn guarded
   (:mod:`pfplan.turn_guard`): with a rotational dof, when the measured turn lies outside the goal's turn range
   (:func:`~pfplan.turn_guard.goal_turn_range`) and the direction turns it further out, the turn is reversed (else
   left compliant, zeroed) where the model has that neither jam nor leave the workspace (rotation first: a peg
   tilted past c/mu wedges, or pressed at the bottom turns further than the rigid parts allow and no state holds
   it; in six dofs the range is the rotation slices' and a turn outside it is always turned back, a zero planned
   turn included, as is a turn past the workspace's in fewer dofs, where a direction turning further out is
   re-planned without its set; and hybrid specs are built at run time, force along the parts a state surely presses:
   :mod:`pfplan.six_dof_hybrid`; with a rotational dof in fewer dofs too, the plan's rows without their turns, the
   planned turn not rescaled and yielding to the torques: :mod:`pfplan.rotating_hybrid`); in a state outside
   SOLGraph replans from it (``replan failed`` when no plan exists from there);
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
   so the part keeps moving one way through states the sensors cannot tell apart (six dofs: a slide along the
   contacts towards the goal, :mod:`pfplan.six_dof_slide`); so does a
   loop from which no re-plan exists. ``loop limit`` ends the run only when neither a plan
   nor such a command exists, or when ``MAX_ESCAPES`` escapes did not end the looping (:mod:`pfplan.loop_escapes`). The
   run-time plans are kept (:class:`~pfplan.run_operators.ReplanMemo`, shared by the trials of
   a campaign); and
4. ends with ``jam`` when a non-goal state holds while the measured pose stays still for
   ``control.jam_time``; a non-goal null state held while every reading for ``jam_time`` is a firm press that fits
   no state is a jam of that state too: the part is re-identified in its SP's best-fitting force state, which is
   entered (``jam`` when there is none; :mod:`pfplan.null_press`); and
5. in hybrid, caps the push along the velocity-controlled translations: once the reading off the spec's force basis
   passes ``control.force_limit`` the motion there yields to it at the damping law's admittance for the rest of the
   hold (:mod:`pfplan.force_ceiling`).

A run that ends without an outcome has timed out; the trial runner says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pfplan.arrays import norm
from pfplan.errors import NoPlanError
from pfplan.force_ceiling import ForceCeiling
from pfplan.goal_claim import PRESS_TIME, HeldPress, force_loop_settled, press_command, settled
from pfplan.identification import classify_reading
from pfplan.loops import with_forbidden
from pfplan.loop_escapes import LoopEscapes
from pfplan.null_press import NullPress, best_fitting
from pfplan.outcomes import Outcome
from pfplan.pipeline import Analysis
from pfplan.plan_model import HybridSpec, ModeSpec
from pfplan import rotating_hybrid
from pfplan.run_operators import Operators
from pfplan.six_dof_hybrid import hybrid_spec
from pfplan.six_dof_turns import is_six_dof
from pfplan.stillness import StillWatch
from pfplan.turn_guard import TurnGuard

#: a goal state is success on a reading of at least GOAL_FORCE * U_M
GOAL_FORCE = 2.0
#: readings in a row that name states other than the held one, never the same twice, after which the last is entered
#: (when the part has moved more than U from where a reading last named the held state, and it is not a goal state;
#: fewer than six dofs)
STALE = 4
#: fewer dofs: the turn guard's take-overs of a state's command in one hold after which its set is re-planned
#: without (:meth:`Executor._swinging`)
SWINGS = 3


@dataclass(frozen=True)
class Decision:
    """What to do now."""

    state: str | None  #: the PF-state the executor believes it is in
    spec: ModeSpec | None  #: the control spec of the operator to apply (None: keep the last; stop before any)
    direction: np.ndarray | None  #: its central direction (scaled)
    outcome: Outcome | None = None  #: set when the run is over


class Executor(LoopEscapes):
    """Run-time identification and operator choice for one trial.

    Parameters
    ----------
    an : the task's analysis (the same partition the plan was made on).
    ops : the operators of the plan.
    mode : ``damping``, ``stiffness`` or ``hybrid``: which spec to return.
    confirm : consecutive identical classifications needed to switch state (else ``STALE`` disagreeing ones).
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
        self._seen = 0  #: readings in a row that named ``_candidate``
        self._disagree = 0  #: readings in a row that named a state other than the held one
        self._named_at: np.ndarray | None = None  #: the measured pose of the last reading that named the held state
        self._six_dof = is_six_dof(an)  #: six dofs: no stale-state rule (:meth:`_stale`), goal presses, run-time hybrid specs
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
        self._turn_guard = TurnGuard(an)  #: the turn guard of the commands (:mod:`pfplan.turn_guard`)
        self._last_pose: tuple[float, np.ndarray] | None = None  #: (time, measured pose) of the last decision
        #: six dofs in hybrid: the plan's hybrid specs force-control every dof, so the run's are built here
        #: (:mod:`pfplan.six_dof_hybrid`)
        self._six_dof_hybrid = mode == "hybrid" and self._six_dof
        #: a rotating task of fewer dofs in hybrid: the plan's specs rescale the turn and press it through
        #: contacts, so the run's are built here too (:mod:`pfplan.rotating_hybrid`)
        self._rotating_hybrid = mode == "hybrid" and rotating_hybrid.applies(an)  # fewer than six dofs
        self._hybrid_specs: dict[tuple, HybridSpec] = {}
        #: six dofs: a goal state presses onto the goal parts before a claim (hybrid too, since 2026-12-24); a
        #: rotating task of fewer dofs in damping and stiffness too (since 2026-12-25: a peg wedged on a rim's
        #: corner read as a goal state) (:mod:`pfplan.goal_claim`); the time that press began (None: not pressing)
        self._press_goal = self._six_dof or (mode != "hybrid" and any(an.task.rotational))
        self._pressed_since: float | None = None
        #: state -> (press direction, its specs: None in hybrid), None: nothing to press
        self._press: dict[str, tuple | None] = {}
        #: six dofs: the held state's press onto the goal when it may be at it (:class:`HeldPress`)
        self._held_press = HeldPress(an)
        #: the turn guard's take-overs of the held state's command in this hold, whether it holds it now, and the
        #: (state, direction) pairs re-planned without for swinging (:meth:`_swinging`)
        self._swings, self._guard_on, self._swung = 0, False, set()
        #: the held null state's press that fits no state (:mod:`pfplan.null_press`); hybrid: the force ceiling
        #: (:mod:`pfplan.force_ceiling`)
        self._null_press = NullPress(an)
        self._ceiling = ForceCeiling(c, an.task.rotational) if mode == "hybrid" else None

    def decide(self, t: float, q_hat: np.ndarray, f_hat: np.ndarray) -> Decision:
        """One decision from the measured configuration (dof units) and force (scaled, N)."""
        d = self._decide(t, q_hat, f_hat)
        if self._ceiling is None or d.outcome is not None or d.state is None:
            return d
        capped = self._ceiling.capped(d.spec, f_hat)
        return d if capped is None else Decision(d.state, capped, d.direction)

    def _decide(self, t: float, q_hat: np.ndarray, f_hat: np.ndarray) -> Decision:
        if self.outcome is not None:
            return Decision(self.state, None, None, self.outcome)
        before, self._last_pose = self._last_pose, (t, np.array(q_hat, dtype=float))
        s = classify_reading(self.an, q_hat, f_hat)
        name = s.name if s is not None else None
        if name is not None and name != self.state:
            self._seen = self._seen + 1 if name == self._candidate else 1
            self._candidate = name
            self._disagree += 1
            if self._seen >= self.confirm or self.state is None or self._stale(name, q_hat):
                self._enter(t, name)
        elif name == self.state:
            self._candidate, self._seen, self._disagree = None, 0, 0
            self._named_at = self._last_pose[1]  # this decision's pose, copied above
        held = self.an.space.state(self.state) if self.state else None
        if self._null_press.step(t, held, s, f_hat):
            best = best_fitting(self.an, held.sp, f_hat)
            if best is None:
                return self._end(Outcome.JAM)
            self._enter(t, best)
        if self.state is None:  # nothing identified yet (outside the uncertain contact subspace)
            return Decision(None, None, None)
        if self.state in self.goals and self._press_goal:
            return self._pressed_goal(t, before, q_hat, f_hat)
        if self.state in self.goals:
            if self._goal_reached(f_hat) and self._settled(before, t, q_hat, f_hat):
                return self._end(Outcome.SUCCESS)
            return Decision(self.state, None, None)  # keep pushing until the reading is firm and the part rests
        if self.outcome is not None:
            return Decision(self.state, None, None, self.outcome)
        stalled = self._press_goal and self._stalled_at_goal(t)
        self._watch_jam(t, q_hat)
        if self.outcome is not None:
            return Decision(self.state, None, None, self.outcome)
        if stalled:
            return self._pressing(self.state, self._press_of(self.state), q_hat)
        return self._command(self.state, q_hat)

    def _stale(self, name: str, q_hat: np.ndarray) -> bool:
        """Whether the held state is stale and the reading's state ``name`` is to be entered: ``STALE`` readings in a
        row named other states (never one twice: a part crossing thin states at about one U a decision, peg-rz-005
        of the seed-2 rotating family, damping trial 0, kept the stale state's command out of the workspace), the
        measured pose lies more than U (along some dof) from where a reading last named the held state, and
        ``name`` is no goal state (a goal is entered only when named ``confirm`` times: one reading of it after
        readings of other states was a false goal in peg_tilt_3dof damping trials 24 and 26 of seed 1). Never in
        six dofs, where the rotation slices' states are many and a slow peg's readings flicker among them while
        it drifts past U (the rule took the peg's damping trial 6 of seed 1 into abcdA_3, to the timeout)."""
        if self._six_dof or self._disagree < STALE or name in self.goals:
            return False
        return self._named_at is None or bool(np.any(np.abs(q_hat - self._named_at) > self.an.cs.U))

    def _stalled_at_goal(self, t: float) -> bool:
        """Six dofs (and a rotating task's damping and stiffness): whether the non-goal state held presses onto the
        goal parts now (:class:`pfplan.goal_claim.HeldPress`); the jam watch starts afresh as that press begins and
        ends."""
        press, restart = self._held_press.step(t, self.sequence[-1][0], self.state,
                                               lambda: self._press_of(self.state) is not None)
        if restart:
            self._still.reset()
        return press

    def _command(self, name: str, q_hat: np.ndarray) -> Decision:
        """The operator of ``name``, its turn guarded (:class:`pfplan.turn_guard.TurnGuard`: the turn reversed or
        zeroed outside the goal's turn range where the model allows; past the workspace's turns in fewer dofs,
        turned back whatever the model says, and a planned direction turning further out re-planned without
        its set, :meth:`_replan_without`, the guarded command going on where none exists); else as planned."""
        if self._turn_guard.turns_out_past_workspace(name, self.ops.central[name], q_hat):
            self._replan_without_set(name)
        d = self.ops.central[name]
        guarded = self._turn_guard.command(name, d, q_hat)
        if self._swinging(name, d, guarded is not None):
            return self._command(name, q_hat)  # the re-planned set, guarded afresh
        if guarded is not None:
            d = guarded[0]
        if self._six_dof_hybrid or self._rotating_hybrid:
            return Decision(name, self._hybrid_spec(name, d, self._turns_past_range(q_hat)), d)
        spec = (self.ops.specs[name] if guarded is None else guarded[1]).of(self.mode)
        return Decision(name, spec, d)

    def _pressed_goal(self, t: float, before, q_hat: np.ndarray, f_hat: np.ndarray) -> Decision:
        """Six dofs (and a rotating task's damping and stiffness), in a goal state: press straight onto the goal parts
        (:func:`pfplan.goal_claim.press_direction`, its turn guarded; in hybrid the run-time spec of that
        direction, :meth:`_hybrid_spec`) and end with ``success`` on a firm reading
        taken while the part rests once the press has acted for :data:`~pfplan.goal_claim.PRESS_TIME`; a state
        with no goal contact to press keeps the last command and is claimed as in fewer dofs."""
        name = self.state
        press = self._press_of(name)
        if press is None:
            if self._goal_reached(f_hat) and self._settled(before, t, q_hat, f_hat):
                return self._end(Outcome.SUCCESS)
            return Decision(name, None, None)
        if self._pressed_since is None:
            self._pressed_since = t
        elif (t - self._pressed_since >= PRESS_TIME - 1e-9 and self._goal_reached(f_hat)
              and self._settled(before, t, q_hat, f_hat)):
            return self._end(Outcome.SUCCESS)
        return self._pressing(name, press, q_hat)

    def _press_of(self, name: str) -> tuple | None:
        """:func:`pfplan.goal_claim.press_command` in ``name`` (no specs in hybrid: built at run time); found once."""
        if name not in self._press:
            self._press[name] = press_command(self.an, name, with_specs=not self._six_dof_hybrid)
        return self._press[name]

    def _pressing(self, name: str, press: tuple, q_hat: np.ndarray) -> Decision:
        """The decision that applies ``press`` (:meth:`_press_of`) in ``name``, its turn guarded."""
        d, specs = press
        guarded = self._turn_guard.command(name, d, q_hat)
        if guarded is not None:
            d, specs = guarded
        if self._six_dof_hybrid:
            return Decision(name, self._hybrid_spec(name, d, self._turns_past_range(q_hat)), d)
        return Decision(name, specs.of(self.mode), d)

    def _hybrid_spec(self, name: str, d: np.ndarray, held: tuple = ()) -> HybridSpec:
        """Hybrid, six dofs: the run-time spec of :func:`pfplan.six_dof_hybrid.hybrid_spec` (force along the
        state's parts' normals, the motion yielding to the reading but along ``held``); a rotating task of
        fewer dofs: :func:`pfplan.rotating_hybrid.hybrid_spec` (the plan's rows without their turns, the
        translation rescaled, the planned turn yielding to the torques but along ``held``); found once per
        state, direction and held dofs."""
        key = (name, d.tobytes(), held)
        spec = self._hybrid_specs.get(key)
        if spec is None:
            build = hybrid_spec if self._six_dof_hybrid else rotating_hybrid.hybrid_spec
            spec = self._hybrid_specs[key] = build(self.an, name, d, held)
        return spec

    def _turns_past_range(self, q_hat: np.ndarray) -> tuple:
        """The rotational dofs whose measured turn lies past the goal's turn range (the turn guard's): there
        the hybrid motion does not yield to the torques, which turned a peg pushed on a wall out of the
        workspace at 0.25 rad/s (hybrid trial 63 of seed 1), the command making no progress."""
        if self._turn_guard.range is None:
            return ()
        rot, toward = self._turn_guard.toward(q_hat)
        return tuple(int(i) for i in rot[toward != 0])

    def _swinging(self, name: str, d: np.ndarray, guarded: bool) -> bool:
        """Fewer dofs: whether the turn guard has now taken over the planned direction ``d`` of the held state
        ``name`` for the ``SWINGS``-th time in this hold, so that its set is re-planned without (once per state and
        direction; :meth:`~pfplan.loop_escapes.LoopEscapes._replan_without`). Reversed at the goal's turn bound, the
        turn brings the part back inside it, the planned turn takes it out again, and so to the timeout: peg_tilt_3dof
        damping trial 10 of seed 1 swung 20-30 mrad every 20-40 ms in ``defghiDE_2`` for 11.5 s. ``True`` when a re-plan
        was made."""
        if self._six_dof:
            return False
        if guarded and not self._guard_on:
            self._swings += 1
        self._guard_on = guarded
        if self._swings < SWINGS:
            return False
        key = (name, d.tobytes())
        if key in self._swung or name not in self.ops.masks:
            return False
        self._swung.add(key)
        self._swings, self._guard_on = 0, False  # the new set's take-overs are counted afresh
        return self._replan_without_set(name)

    def _replan_without_set(self, name: str) -> bool:
        """Re-plan from ``name`` without its set, besides what the run forbids already (counted as a re-plan);
        ``False`` when no plan exists so (the state keeps its set) or it has none."""
        self.replans += 1
        if name not in self.ops.masks:
            return False
        return self._replan_without(name, [with_forbidden(self._forbidden, {name: self.ops.masks[name]})])

    def _enter(self, t: float, name: str) -> None:
        self.state = name
        self._swings, self._guard_on = 0, False
        self._named_at = self._last_pose[1] if self._last_pose is not None else None
        self._held_press.enter()
        if name not in self.goals:
            self._pressed_since = None  # a press onto the goal goes on from one goal state to the next
        self._candidate, self._seen, self._disagree = None, 0, 0
        self._still.reset()
        self._null_press.reset()
        if self._ceiling is not None:
            self._ceiling.reset()
        before = self.sequence[-1][1] if self.sequence else None
        self._came_with.append(self.ops.central.get(before) if before is not None else None)
        self.sequence.append((t, name))
        self.visits[name] = self.visits.get(name, 0) + 1
        if name not in self.goals and self.visits[name] > self.loop_limit:
            self._escape(name)
            return
        if name not in self.goals and name not in self.ops.specs:
            self._replan(name)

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
        return norm(np.asarray(f_hat, dtype=float)) >= GOAL_FORCE * self.an.task.uncertainty.force_magnitude

    def _settled(self, before: tuple[float, np.ndarray] | None, t: float, q_hat: np.ndarray, f_hat: np.ndarray) -> bool:
        """:func:`pfplan.goal_claim.settled` in the state held; six dofs in hybrid, its press's force loop too
        (:func:`~pfplan.goal_claim.force_loop_settled`)."""
        return (settled(self.an, self.state, before, t, q_hat)
                and (not self._six_dof_hybrid or force_loop_settled(self.an, self.state, f_hat)))

    def _watch_jam(self, t: float, q_hat: np.ndarray) -> None:
        s = self.an.space.state(self.state)
        if s.null_force:
            self._still.reset()
        elif self._still.update(t, q_hat):
            self.outcome = Outcome.JAM

    def _end(self, outcome: Outcome) -> Decision:
        self.outcome = outcome
        return Decision(self.state, None, None, outcome)
