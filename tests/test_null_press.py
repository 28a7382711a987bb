"""A held null state pressing with readings that fit no state (pfplan/null_press.py, issue 9): the executor's jam of it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from pfplan.executor import Executor
from pfplan.pipeline import solve
from pfplan.run_operators import Operators

ABOVE_FLOOR = np.array([0.08, 0.002])  #: aO with no force


def _ex(an, mode="hybrid", **control):
    if control:
        an = replace(an, task=replace(an.task, control=replace(an.task.control, **control)))
    return Executor(an, Operators.from_solution(an, solve(an)), mode)


def test_a_null_state_pressed_with_readings_that_fit_no_state_is_a_jam_of_it(corner):
    """Held aO above the floor, the reading a firm push down (0, -4) N that fits no state (the floor pushes up):
    the null state's jam watch is off, so before this rule aO was held to the timeout. For ``jam_time`` it holds;
    then the part is re-identified in aO's SP's best-fitting force state, which is entered and commanded. A light
    reading, or one that fits a state, restarts the count."""
    c = corner.task.control
    ex = _ex(corner, mode="damping")
    assert ex.decide(0.0, ABOVE_FLOOR, np.zeros(2)).state == "aO"
    sp = corner.space.state("aO").sp
    t, down = 0.0, np.array([0.0, -4.0])
    while t < c.jam_time - 0.015:
        t += 0.01
        d = ex.decide(t, ABOVE_FLOOR, down)
        assert d.state == "aO" and d.outcome is None
    for _ in range(3):
        t += 0.01
        d = ex.decide(t, ABOVE_FLOOR, down)
    s = corner.space.state(d.state)
    assert d.outcome is None and not s.null_force and not s.goal and s.sp == sp
    assert d.spec is not None and [n for _, n in ex.sequence][-2:] == ["aO", d.state]
    um = corner.task.uncertainty.force_magnitude
    for reading in (lambda k: np.array([0.0, -1.5 * um]),  # light: under 2 U_M
                    lambda k: down if k % 50 else np.zeros(2)):  # firm, but aO's own reading every 0.5 s
        again = _ex(corner, mode="damping")
        again.decide(0.0, ABOVE_FLOOR, np.zeros(2))
        assert all(again.decide(0.01 * k, ABOVE_FLOOR, reading(k)).state == "aO" for k in range(1, 300))


def test_the_module_examples_hold():
    import doctest

    import pfplan.null_press

    assert doctest.testmod(pfplan.null_press).failed == 0
