"""The planner (DESIGN.md §5): sequence, operators, filtering, branching, SOLGraph, loops.

1. **Sequence**: a shortest path of contiguous states from an initial state to a goal (or
   to a state already solved), over the transitions some non-failing direction can make;
   fewest states first, then fewest force states. Where a state has a guaranteed way to the
   goal (finite worst-case steps, :func:`pfplan.goal_distance.strong_steps`), only directions whose every
   possible successor is closer in that sense count, so such parts of a plan cannot loop.
2. **Operators**: for each step the directions that may produce it and neither jam nor
   leave the workspace; of those, the best ranked by :func:`pfplan.operator_choice.choose` (no loop closed,
   worst-case progress, fewest possible successors, among sets at least :data:`~pfplan.operator_choice.MIN_WIDTH`
   directions wide), then the widest connected range.
3. **Filtering**: consecutive operator sets with common directions are intersected.
4. **Branching**: every possible successor not yet solved is planned from in turn. A
   successor that cannot reach the goal is cut off by removing the directions that lead
   to it from its predecessors' sets, when something is left; otherwise there is no plan.
5. **Loops** (:mod:`pfplan.loops`): the strongly connected components of SOLGraph, with
   the frontiers noise alone can cross; *repetitive* when two of their states' central
   directions are more than 90 degrees apart, else *pseudo*. :func:`plan` avoids repetitive
   loops where an alternative exists (DESIGN.md §5.5): it forbids, in one state of a
   two-state cycle between null-force states (translational tasks), the way to the other,
   or in one state of the offending pair the directions that lead back into the component
   (else the set it chose), and plans again, keeping a change only when it leaves fewer
   repetitive loops (fewer states in them) and no more repetitive cycles of two states, in
   all and between null-force states (:func:`pfplan.loops.reversals`: a change inside a
   component that is repetitive already can shrink it by adding one, the new command sending
   the part straight back), within ``MAX_REPAIRS`` re-plans; those it cannot avoid are
   reported with the reason.
6. **Common operator**: the intersection of all sets, when it is not empty.

The planner sees a task's PF-states only through :class:`~pfplan.state_space.StateSpace`
(states, successors and failing directions, initial and goal states, SP centres), so the
dense grid and the on-demand method of DESIGN.md §11 plan alike.
"""

from __future__ import annotations

import numpy as np

from pfplan.errors import NoPlanError
from pfplan.goals import describe
from pfplan.loops import Loop, plan_loops, noise_edges, reversals, ways_into, with_forbidden
from pfplan.goal_distance import Depths, adjacency, feasible_edges, goal_directions, shortest_to, steps_to_goal, strong_steps
from pfplan.operator_choice import MIN_WIDTH, Ranking, choose, step_mask
from pfplan.solution import Operator, Solution
from pfplan.state_space import StateSpace

#: at most this many re-plans are spent avoiding repetitive loops
MAX_REPAIRS = 12


class _Forbidding:
    """A state space with some directions forbidden in some states (a read-only view).

    A forbidden direction counts as failing (``bad``), so the planner neither chooses it
    nor counts the transitions only it makes; everything else is the space's own.
    """

    def __init__(self, space: StateSpace, forbid: dict[str, np.ndarray]):
        self._space = space
        self.forbid = forbid

    def __getattr__(self, attr: str):
        return getattr(self._space, attr)

    def bad(self, name: str) -> np.ndarray:
        f = self.forbid.get(name)
        return self._space.bad(name) if f is None else self._space.bad(name) | f


class _Solved:
    """The operator sets chosen so far, with the possible successors of each under its set.

    The planner asks, for every state it plans from, which solved states can reach it
    (:meth:`ancestors`); the transitions are kept here, with their reverse, as the sets
    are chosen or narrowed, rather than found again from all the sets each time.
    """

    def __init__(self, space: StateSpace):
        self._space = space
        self.ops: dict[str, np.ndarray] = {}  #: state -> (M,) bool, its operator set
        self._succ: dict[str, set[str]] = {}
        self._pred: dict[str, set[str]] = {}

    def set(self, name: str, mask: np.ndarray) -> None:
        """Give ``name`` the operator set ``mask`` (M,), replacing any it had."""
        for c in self._succ.get(name, ()):
            self._pred[c].discard(name)
        self.ops[name] = mask
        self._succ[name] = self._space.successor_set(name, mask)
        for c in self._succ[name]:
            self._pred.setdefault(c, set()).add(name)

    def successors(self, name: str) -> set[str]:
        """The possible successors of solved ``name`` under its set."""
        return self._succ[name]

    def ancestors(self, name: str) -> set[str]:
        """Solved states from which ``name`` can be reached under their sets (not ``name``)."""
        out: set[str] = set()
        stack = [name]
        while stack:
            for p in self._pred.get(stack.pop(), ()):
                if p not in out and p != name:
                    out.add(p)
                    stack.append(p)
        return out




def plan(space: StateSpace, initial: list[str] | None = None,
         forbid: dict[str, np.ndarray] | None = None, avoid_loops: bool = True,
         goal_ward: bool = True) -> Solution:
    """Plan from the initial states to the goal; return the complete solution graph.

    Parameters
    ----------
    space : the task's PF-states (:class:`~pfplan.state_space.StateSpace`).
    initial : the states to plan from (default: the task's initial states).
    forbid : directions (``(M,)`` bool masks) no operator of a state may hold, e.g. the
        operators of a loop met at run time.
    avoid_loops : re-plan to avoid repetitive loops (module docstring, item 5).
    goal_ward : where progress is not guaranteed, prefer transitions and directions towards
        the goal (:func:`goal_directions`); ``False`` is the earlier rule, kept for tests.

    Raises
    ------
    NoPlanError
        When some initial state (or a branch that cannot be avoided) has no way to a goal.
    """
    forbid = dict(forbid or {})
    goals = space.goal_states()
    goalward = goal_directions(space, goals) if goal_ward else None  # once: each re-plan uses it
    memo: dict = {}  # the direction sets' components and the ranking keys, for every pass below
    sol = _plan_once(_Forbidding(space, forbid), initial, goalward, memo)
    if not avoid_loops:
        return sol
    tried, budget = set(), MAX_REPAIRS
    while budget > 0 and _badness(sol) > (0, 0):
        better, cycles = None, _cycle_counts(space, sol)
        for lp in (lp for lp in sol.loops if lp.kind == "repetitive"):
            for x, mask in _repairs(space, sol, lp):
                key = (x, mask.tobytes())
                if key in tried or budget <= 0:
                    continue
                tried.add(key)
                budget -= 1
                trial = with_forbidden(forbid, {x: mask})
                try:
                    new = _plan_once(_Forbidding(space, trial), initial, goalward, memo)
                except NoPlanError:
                    continue
                if _badness(new) < _badness(sol) and all(n <= o for n, o in zip(_cycle_counts(space, new), cycles)):
                    better = (trial, new)
                    break
            if better is not None:
                break
        if better is None:
            break
        forbid, sol = better
    for lp in sol.loops:
        if lp.kind == "repetitive":
            lp.reason = (f"not avoided: {len(tried)} alternative operator sets tried in its states (the ways back "
                         "into it forbidden, or the chosen set) left no plan or no fewer repetitive loops; "
                         "the executor watches it and re-plans when it repeats")
    return sol


def _badness(sol: Solution) -> tuple[int, int]:
    rep = [lp for lp in sol.loops if lp.kind == "repetitive"]
    return len(rep), sum(len(lp.component) for lp in rep)


def _reversals(sol: Solution) -> list[tuple[str, str]]:
    """The repetitive cycles of two states of ``sol`` (:func:`pfplan.loops.reversals`)."""
    return reversals(sol.transitions, {s: op.central for s, op in sol.operators.items()})


def _in_free_space(space: StateSpace, pair: tuple[str, str]) -> bool:
    """Whether both states of a two-state cycle are null-force states (no contact force tells them apart)."""
    return all(space.state(s).null_force for s in pair)


def _cycle_counts(space: StateSpace, sol: Solution) -> tuple[int, int]:
    """The repetitive cycles of two states of ``sol``, in all and between null-force states: a repair is
    kept only with neither more (it must not trade a cycle in contact, where the force tells the states
    apart, for one in free space)."""
    rev = _reversals(sol)
    return len(rev), sum(_in_free_space(space, pair) for pair in rev)


def _repairs(space: StateSpace, sol: Solution, lp: Loop):
    """Candidate forbids that may break repetitive loop ``lp``, as ``(state, mask)``: first, for
    each repetitive cycle of two null-force states inside its component (:func:`_reversals`), in
    each of the two the directions leading to the other; then for the two states of its witness
    that command opposite motions, then the rest of its component in state order, the
    directions leading back into the component, then the set the plan chose there.

    The null-force cycles come first: with no contact force to sense, a run between them
    repeats with nothing learnt (one command sends the part into the other state, whose command
    sends it straight back), and forbidding only the way to the other state leaves each state
    the rest of its set. In a large component the witness and state order reached them only
    after the budget was spent (slot-013 of the seed-2 family: ``abcdeO`` and ``cdeO`` above
    the rim; BENCHMARKS.md). Translational tasks only, where it was measured: it changed the
    plans of two shipped rotating pegs with no gain (the seed-2 rotating family lost one trial, more
    re-plans on peg_hole_ry) and the six-dof peg's, not measured there."""
    comp = set(lp.component)
    for a, b in (() if any(space.task.rotational) else _reversals(sol)):
        if a in comp and b in comp and _in_free_space(space, (a, b)):
            for x, y in ((a, b), (b, a)):
                way = ways_into(space, x, {y})
                if way.any():
                    yield x, way
    order = list(dict.fromkeys([lp.states[0], lp.states[_far_index(sol, lp)]] + list(lp.component)))
    for x in order:
        if x not in sol.operators:
            continue
        back = ways_into(space, x, comp)
        if back.any():
            yield x, back
        yield x, sol.operators[x].mask.copy()


def _far_index(sol: Solution, lp: Loop) -> int:
    """Index in the witness of the state whose command is farthest from the first state's."""
    c0 = sol.operators[lp.states[0]].central
    dots = [float(c0 @ sol.operators[s].central) if s in sol.operators else 1.0 for s in lp.states]
    return int(np.argmin(dots))


def _plan_once(space: "_Forbidding", initial: list[str] | None = None,
               goalward: dict[str, np.ndarray] | None = None, memo: dict | None = None) -> Solution:
    """One pass of the paper's procedure (module docstring, items 1-4 and 6); ``goalward``
    from :func:`goal_directions` (``None``: the earlier rule); ``memo`` keeps the components of
    direction sets (:func:`pfplan.operator_choice._components`) and the rankings' keys across passes."""
    goals = space.goal_states()
    if not goals:
        raise NoPlanError(f"no PF-state is a goal: no state's hypotheses all satisfy the goal ({describe(space.task)})"
                          " (is the goal reachable inside the workspace?)")
    initial = list(initial) if initial is not None else space.initial_states()
    if not initial:
        raise NoPlanError("the start region lies outside every SP (inside an obstacle or outside the workspace)")
    solved = _Solved(space)
    ops = solved.ops  # read here; changed only through solved.set
    # a run keeps its common directions only while MIN_WIDTH remain: intersected down to one or two of a dense
    # circle or sphere's candidates, every state of the run got the one command they all allow (corner-000 of the
    # 2-dof family of seed 2: straight down, a frictionless slide down a 10.6 deg floor at 0.18 of the speed, a
    # timeout). Six dofs keep any common direction: their few hundred candidates (DESIGN.md section 11) are far
    # apart, so MIN_WIDTH of them is a wide spread, and the six-dof peg's damping trials took 2-3 times as long
    # with it, one of 20 timing out (BENCHMARKS.md, "The planner's filtering")
    shared = MIN_WIDTH if space.task.n < 6 else 1
    # a path through a solved state re-chose its set as a step of the new run (2 and 3 dof); in six dofs it
    # ends there, keeping that state's set: a null state at a hole's mouth (square-peg-005 of seed 2,
    # abcdO_39) otherwise took the sideways command of whichever chamfer contact state was planned through
    # it last (+y or -y by the order of the queue), not the one chosen for it (BENCHMARKS.md, "Six dofs: a
    # solved state's set kept")
    keep_solved = space.task.n >= 6
    dead: set[str] = set()
    queue = list(initial)
    parents: dict[str, set[str]] = {}
    depth = Depths({gname: 0 for gname in goals})  # steps to a goal along the plan

    graphs_for = None  # the dead states the graphs below were made for
    while queue:
        s0 = queue.pop(0)
        if s0 in dead:  # reached again by a state planned after it was cut off: cut it there too
            _cut(space, solved, parents, s0)
            continue
        if s0 in ops or s0 in goals:
            continue
        if graphs_for != dead:  # they change only when a branch is cut off
            strong = strong_steps(space, goals, dead, None if memo is None else memo.setdefault("successors", {}))
            g = feasible_edges(space, goals, dead, strong, goalward,
                               None if memo is None else memo.setdefault("edges", {}))
            togo = steps_to_goal(g, goals)
            adj = adjacency(g)
            ranking = Ranking(space, togo, strong, goalward,
                               None if memo is None else memo.setdefault("base", {}))
            graphs_for = set(dead)
        # avoid closing a loop: first try without the solved states that can reach s0
        ancestors = solved.ancestors(s0)
        path = shortest_to(adj, s0, depth, ancestors)
        if path is None:
            path = shortest_to(adj, s0, depth)
        if path is None:
            if s0 in initial:
                names = sorted(goals)
                shown = ", ".join(names[:8]) + (f" and {len(names) - 8} more" if len(names) > 8 else "")
                raise NoPlanError(f"no plan from initial state {s0}: every operator jams, leaves the workspace, or "
                                  f"leads to states that cannot reach a goal state (the goal states: {shown})")
            dead.add(s0)
            _cut(space, solved, parents, s0)
            continue
        if keep_solved:  # six dofs: the path joins the solved states at the first it meets
            path = next((path[:k + 1] for k in range(1, len(path) - 1) if path[k] in ops), path)
        # operators, filtered as they are chosen: a step keeps to the directions it shares
        # with the run of steps before it when there are enough (one command for several steps)
        masks, current = [], None
        for a, b in zip(path[:-1], path[1:]):
            step = step_mask(space, a, b, strong)
            if current is not None and np.count_nonzero(step & current) >= shared:
                current = choose(space, a, step & current, ranking, ancestors, memo)
                for k in range(len(masks) - 1, -1, -1):
                    if not (masks[k] & current).any():
                        break
                    masks[k] = masks[k] & current
            else:
                current = choose(space, a, step, ranking, ancestors, memo)
            masks.append(current)
        # a run's sets are its intersection, joined to the set of the solved state reached
        nxt = ops.get(path[-1])
        for k in range(len(masks) - 1, -1, -1):
            if nxt is not None and (masks[k] & nxt).any():
                masks[k] = masks[k] & nxt
            nxt = masks[k]
        for k, a in enumerate(path[:-1]):
            depth[a] = len(path) - 1 - k + depth[path[-1]]
        for a, m in zip(path[:-1], masks):
            solved.set(a, m)
        # branching
        for a in path[:-1]:
            for c in sorted(solved.successors(a)):
                parents.setdefault(c, set()).add(a)
                if c not in ops and c not in goals:
                    queue.append(c)
        # every possible successor of a solved state is now solved, a goal, dead or queued: a
        # set only gains successors in the loop above, a cut only narrows sets, and a state
        # leaves the queue solved or dead, so nothing is left to re-branch
    return _assemble(space, initial, solved, goals)


def _cut(space, solved: _Solved, parents: dict[str, set[str]], s0: str) -> None:
    """Remove from the solved states' sets the directions that may lead to dead ``s0``.

    Raises
    ------
    NoPlanError
        A state's every direction may lead there.
    """
    ops = solved.ops
    for p in sorted(parents.get(s0, ())):
        if p not in ops:
            continue
        keep = ops[p] & ~space.successors(p).get(s0, np.zeros_like(ops[p]))
        if not keep.any():
            raise NoPlanError(f"no plan: from {p} every operator may lead to {s0}, from which no operator "
                              f"reaches a goal state")
        solved.set(p, keep)


def _assemble(space: StateSpace, initial: list[str], solved: _Solved, goals: set[str]) -> Solution:
    ops = solved.ops
    reached: list[str] = []
    stack = [s for s in initial]
    seen = set()
    transitions = []
    while stack:
        s = stack.pop(0)
        if s in seen:
            continue
        seen.add(s)
        reached.append(s)
        if s in goals:
            continue
        for c in sorted(solved.successors(s)):
            transitions.append((s, c))
            stack.append(c)
    operators = {}
    for s in reached:
        if s in goals:
            continue
        central, margin = space.central_direction(ops[s])
        operators[s] = Operator(mask=ops[s], central=central, margin=margin)
    order = {s.name: s.index for s in space.states}
    central = {s: op.central for s, op in operators.items()}
    loops = plan_loops(transitions, central, order, noise_edges(space, reached, central))
    common_mask = np.all([operators[s].mask for s in operators], axis=0) if operators else None
    common = None
    if common_mask is not None and common_mask.any():
        c, m = space.central_direction(common_mask)
        common = Operator(mask=common_mask, central=c, margin=m)
    return Solution(initial=list(initial), states=sorted(reached, key=order.get), transitions=sorted(transitions),
                    operators=operators, loops=loops, common=common, goals=sorted(g for g in goals if g in reached))
