"""Operator choice (DESIGN.md §5, item 2): which of a step's directions the planner keeps.

:func:`choose` ranks a state's directions by the loops they close, their worst-case and optimistic
progress to the goal, the goal band and their successor count (:class:`Ranking`), and keeps the
widest connected range of the best-ranked directions at least :data:`MIN_WIDTH` wide.
"""

from __future__ import annotations

import numpy as np

from pfplan.goal_distance import goal_band, progress
from pfplan.state_space import StateSpace

#: narrowest operator set (in candidate directions) the successor-count criterion may pick
MIN_WIDTH = 4


class Ranking:
    """The measures :func:`choose` ranks a state's directions by, but the loops they close.

    Per direction: the largest ``strong`` and ``togo`` of its possible successors, the goal
    band and the number of successors, folded into one integer ``base`` key per state, made
    once per state for one set of measures (the planner changes them only when a branch is
    cut off); :meth:`key` adds the loop count, which depends on the states to avoid.
    """

    def __init__(self, space: StateSpace, togo: dict[str, int], strong: dict[str, float] | None = None,
                 goalward: dict[str, np.ndarray] | None = None, shared: dict | None = None):
        self._space = space
        self._togo, self._strong, self._goalward = togo, strong, goalward
        self._base: dict[str, tuple[np.ndarray, int]] = {}
        #: base keys by everything they are made of (the state and its successors' measures), for
        #: the rankings of the re-plans of one :func:`pfplan.planner.plan` call (``goalward`` the same for all)
        self._shared = shared

    def _base_key(self, name: str) -> tuple[np.ndarray, int]:
        """(M,) the key without loops, and the factor of the loop count."""
        if name not in self._base:
            space, togo, strong = self._space, self._togo, self._strong
            succ = space.successors(name)
            names = sorted(succ)
            far = len(space.states) + 1
            sig = None
            if self._shared is not None:
                sig = (name, far, tuple(togo.get(c, far) for c in names),
                       None if strong is None else tuple(int(min(strong.get(c, np.inf), far)) for c in names),
                       strong is not None and bool(np.isfinite(strong.get(name, np.inf))))
                if sig in self._shared:
                    self._base[name] = self._shared[sig]
                    return self._base[name]
            M = len(space.dirs)
            worst = np.zeros(M, int)
            worst_strong = np.zeros(M, int)
            for c in names:
                worst = np.maximum(worst, np.where(succ[c], togo.get(c, far), 0))
                v = strong.get(c, np.inf) if strong is not None else 0
                worst_strong = np.maximum(worst_strong, np.where(succ[c], int(min(v, far)), 0))
            count = space.successor_count(name)
            band = goal_band(space, name, strong, self._goalward)
            bucket = 0 if band is None else band
            base = ((worst_strong * 3 + bucket) * (far + 1) + worst) * (len(names) + 1) + count
            self._base[name] = base, (far + 1) * 3 * (far + 1) * (len(names) + 1)
            if sig is not None:
                self._shared[sig] = self._base[name]
        return self._base[name]

    def goalward_of(self, name: str) -> np.ndarray | None:
        """The goal direction of ``name`` (:func:`pfplan.goal_distance.goal_directions`), if any."""
        return None if self._goalward is None else self._goalward.get(name)

    def key(self, name: str, avoid: set[str]) -> np.ndarray:
        """(M,) integers, lower first: loops closed (successors in ``avoid``), then worst-case
        progress, goal band, optimistic progress, successor count (:func:`choose`)."""
        base, factor = self._base_key(name)
        succ = self._space.successors(name)
        looping = [succ[c] for c in sorted(succ) if c in avoid]
        return np.sum(looping, axis=0) * factor + base if looping else base


def _components(space: StateSpace, mask: np.ndarray, memo: dict | None) -> list[np.ndarray]:
    """``space.dirs.components(mask)``, kept in ``memo`` by the mask's bytes (the re-plans of one
    :func:`pfplan.planner.plan` call meet the same sets again)."""
    if memo is None:
        return space.dirs.components(mask)
    memo = memo.setdefault("components", {})
    key = mask.tobytes()
    if key not in memo:
        memo[key] = space.dirs.components(mask)
    return memo[key]


def choose(space: StateSpace, name: str, mask: np.ndarray, ranking: Ranking,
            avoid: set[str] = frozenset(), memo: dict | None = None) -> np.ndarray:
    """Operator choice: no loops, best worst-case progress, fewest successors, widest range.

    Directions are ranked by how many of their possible successors are in ``avoid`` (the
    solved states that lead here, so a successor among them closes a loop), then by the
    largest ``strong`` value of their successors (the worst-case number of transitions to
    a goal under the best directions, :func:`pfplan.goal_distance.strong_steps`), then by the largest ``togo``
    (steps to a goal over the feasible transitions, the optimistic count), then by how
    many successors they may produce (:class:`Ranking`); sets narrower than ``MIN_WIDTH``
    directions are skipped. Where ``strong`` gives no guarantee, directions within 45
    degrees of ``goalward`` (:func:`pfplan.goal_distance.goal_directions`) come before the largest ``togo``, and
    those within 90 degrees before the rest.
    """
    key = ranking.key(name, avoid)
    for k in np.unique(key[mask]):
        sub = mask & (key == k)
        if np.count_nonzero(sub) < MIN_WIDTH:  # no component of it can be wide enough
            continue
        best = max(_components(space, sub, memo), key=len)
        if len(best) >= MIN_WIDTH:
            out = np.zeros_like(mask)
            out[best] = True
            return out
    out = np.zeros_like(mask)
    out[_fallback(space, name, _components(space, mask, memo), key, ranking.goalward_of(name))] = True
    return out


def _fallback(space: StateSpace, name: str, comps: list[np.ndarray], key: np.ndarray,
              goalward: np.ndarray | None) -> np.ndarray:
    """The set :func:`choose` keeps when no rank of directions holds :data:`MIN_WIDTH` contiguous ones: the
    widest component of them all (2 and 3 dof). In six dofs, where a state's few sound directions among the
    candidates are far apart and the ranks differ by loop counts that are noise (a null state at a hole's
    mouth: each of its nine sound directions closes 10-27 loops), the component holding the direction
    nearest the state's goal direction (the insertion, for a free peg over the hole), then the best-ranked,
    then the widest, then the one of the lowest candidate index, whatever the components' order: no tie
    between mirror directions is left to the order they come in (BENCHMARKS.md, "Six dofs: the null states' fallback towards the goal")."""
    if space.dirs.n < 6 or goalward is None:
        return max(comps, key=len)
    D = space.dirs.vectors
    return max(comps, key=lambda c: (round(float(np.max(D[c] @ goalward)), 9), -int(np.min(key[c])), len(c),
                                     -int(np.min(c))))


def step_mask(space: StateSpace, s: str, c: str, strong: dict[str, float] | None = None) -> np.ndarray:
    return space.successors(s)[c] & progress(space, s, strong)
