"""A held null state pressing with readings that fit no state: a jam of that state (issue 9; DESIGN.md §7).

The executor's jam watch (:class:`pfplan.stillness.StillWatch`) is off in a null-force state: a null state's part
moves freely, and a still one is a part resting between commands. But a null state whose reading is a firm press
that no state explains is not free: on square-peg-004 of the six-dof family of seed 2 (damping trial 0) the held
``abcdO_4``'s sideways command (0.5, 0.87, 0, ...) pressed the peg, tilted 40-45 mrad, into two walls of the hole for
11 s; its readings, (-2.4, -4.2, 0.1) N, fitted no state at any decision (:func:`pfplan.identification.
classify_reading` gave None), so the null state stayed held and the run timed out; the pose crept 0.8 mm in that
time, so no stillness rule saw it either.

The rule (:class:`NullPress`): when a non-goal null state is held and every decision for ``control.jam_time`` has had a
firm reading (``|f̂| >= PRESSED * U_M``) that classifies in no state, the press is evidence the held state is wrong.
The executor then re-identifies the part in the best-fitting force state of the held state's SP
(:func:`best_fitting`: of its non-goal force states, the one whose force directions come nearest the reading) and
enters it, as a new identification: its operator is applied (a state outside SOLGraph is re-planned from), and
its jam watch is on, so a part that stays put there ends in ``jam`` as elsewhere. With no such state the run ends in
``jam`` at once. A reading that fits a state, a light one, or another state held restarts the count.
"""

from __future__ import annotations

import numpy as np

#: a reading at least this many times U_M is a press (the executor's firm reading, :data:`pfplan.executor.GOAL_FORCE`)
PRESSED = 2.0


class NullPress:
    """How long the held null state has pressed with readings that fit no state (mutable: one per executor).

    >>> from types import SimpleNamespace as NS
    >>> an = NS(task=NS(control=NS(jam_time=1.0), uncertainty=NS(force_magnitude=1.0)))
    >>> w, null = NullPress(an), NS(null_force=True, goal=False)
    >>> [w.step(t, null, None, np.array([3.0, 0.0])) for t in (0.0, 0.5, 1.0)]
    [False, False, True]
    >>> w.step(1.1, null, NS(), np.array([3.0, 0.0])), w.step(1.2, null, None, np.array([1.0, 0.0]))
    (False, False)
    """

    def __init__(self, an):
        self.duration = float(an.task.control.jam_time)
        self.firm = PRESSED * float(an.task.uncertainty.force_magnitude)
        self.since: float | None = None  #: when the press began (None: not pressing)
        self.times = 0  #: how often the rule acted in the run (for traces)

    def reset(self) -> None:
        self.since = None

    def step(self, t: float, held, reading, f_hat: np.ndarray) -> bool:
        """Whether the held state ``held`` (a :class:`~pfplan.pfstates.PFState`) has pressed for ``jam_time`` with
        readings that fit no state; ``reading`` is this decision's classification (None: no state)."""
        if (held is None or not held.null_force or held.goal or reading is not None
                or float(np.linalg.norm(f_hat)) < self.firm):
            self.since = None
            return False
        if self.since is None:
            self.since = t
        if t - self.since >= self.duration - 1e-9:
            self.since = None
            self.times += 1
            return True
        return False


def best_fitting(an, sp: int, f_hat: np.ndarray) -> str | None:
    """The non-goal force state of SP ``sp`` whose force directions come nearest the reading ``f_hat`` (largest
    cosine; the first in state order on a tie), or None when the SP has none."""
    d = np.asarray(f_hat, dtype=float)
    d = d / float(np.linalg.norm(d))
    D = an.partition.dirs.vectors
    best, fit = None, -np.inf
    for s in an.partition.states:
        if s.sp != sp or s.null_force or s.goal or not len(s.directions):
            continue
        c = float(np.max(D[s.directions] @ d))
        if c > fit:
            best, fit = s.name, c
    return best
