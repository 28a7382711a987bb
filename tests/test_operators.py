"""Transition rules (pfplan/operators.py) against damper rollouts: from configurations in a
state, the part moved by the generalized damper under a direction of the state's operator
set reaches only states the model lists as possible successors of that direction.

The rollouts found two gaps of the model, which a fix would change plan files for (issue 6
allows no behaviour change): the rollout test lets exactly these through, and each has a
strict ``xfail`` test that will pass, and so fail, once the model is fixed.

1. A frontier fewer than ``MIN_FACES`` grid faces long is taken for a corner point, so the
   one-cell-wide SPs inside the chamfered slot are not contiguous with those below them.
2. Successors are CGraph neighbours only, but a contact made can turn the reaction at once
   past a force region (DESIGN.md §4's general form does not ask for contiguity).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, assume, given, settings
from hypothesis import strategies as st

from conftest import ROOT, analysis
from damper_world import DamperWorld, first_transition, start_in
from pfplan.cgraph import MIN_FACES
from pfplan.pipeline import solve

TASKS_2D = ["block_corner_2d.yaml", "chamfer_slot_2d.yaml", "peg_hole_2d.yaml"]


def _plan(task):
    an = analysis(str(ROOT / "tasks" / task))
    return an, solve(an)


def _narrow_frontier(an, a: str, b: str) -> bool:
    """Gap 1: the SPs of ``a`` and ``b`` share a frontier fewer than MIN_FACES grid faces long,
    which the CGraph takes for a corner point (the SPs inside the chamfered slot are one cell wide)."""
    p, c = an.space.state(a).sp, an.space.state(b).sp
    return p != c and 0 < an.frontiers.faces.get((min(p, c), max(p, c)), 0) < MIN_FACES


def _force_jump(an, a: str, b: str, held, now) -> bool:
    """Gap 2: a contact made turns the reaction at once into a force region not contiguous
    with that of ``a`` (the peg meeting the bottom while pressed on the wall: bdB -> bdD
    past bdBD); the model lists CGraph neighbours only."""
    return not an.cgraph.has_edge(a, b) and bool(now - held)


@pytest.mark.parametrize("task", TASKS_2D)
@settings(max_examples=10, deadline=None, derandomize=True, phases=[Phase.explicit, Phase.generate],
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(pick=st.integers(0, 10**6), which=st.integers(0, 10**6), seed=st.integers(0, 2**31))
def test_a_damper_rollout_reaches_only_the_possible_successors_of_its_direction(task, pick, which, seed):
    an, sol = _plan(task)
    names = sorted(sol.operators)
    name = names[pick % len(names)]
    s, mask = an.space.state(name), sol.operators[name].mask
    j = int(np.flatnonzero(mask)[which % int(mask.sum())])
    delta = an.space.dirs.vectors[j]
    w = start_in(an, s, delta, np.random.default_rng(seed))
    assume(w is not None)
    reached, held, now = first_transition(an, s, delta, w, 0.1 * float(np.min(an.cs.U)))
    if reached is None:  # no other state met: the part came to rest, where the model knows it may
        assert np.linalg.norm(w.motion(delta)[0]) < 1e-9 and (s.goal or an.space.comes_to_rest(name, delta))
        return
    succ = an.space.successors(name)
    if reached in succ and succ[reached][j]:
        return
    assert _narrow_frontier(an, name, reached) or _force_jump(an, name, reached, held, now), \
        f"{name} -> {reached} under direction {j}: not a possible successor (contacts {sorted(held)} -> {sorted(now)})"


@pytest.mark.xfail(strict=True, reason="gap 1: a frontier one grid face long is no CGraph edge (MIN_FACES)")
def test_sliding_down_the_chamfered_slot_wall_is_a_possible_transition():
    an, _ = _plan("chamfer_slot_2d.yaml")
    assert _narrow_frontier(an, "cC", "cgC")
    assert an.cgraph.has_edge("cC", "cgC")


@pytest.mark.xfail(strict=True, reason="gap 2: successors are CGraph neighbours only; a contact made can skip a region")
def test_meeting_the_bottom_while_pressed_on_the_wall_is_a_possible_transition():
    """Pressed on the hole's wall b, commanded down and slightly into it, the peg meets the
    bottom d in the concave corner bd: its reaction turns from along b's normal to within
    U_phi of d's, from bdB's force region into bdD's, which are not contiguous."""
    an, _ = _plan("peg_hole_2d.yaml")
    space, cs = an.space, an.cs
    b, d = (cs.hypotheses[cs.index(x)].surfaces[0] for x in "bd")
    delta = np.array([np.cos(np.radians(-94.5)), np.sin(np.radians(-94.5))])
    j = int(space.dirs.nearest(delta)[0])
    corner = cs.hypotheses[cs.index("bd")].points[0]
    w = DamperWorld(an, corner + np.array([0.0, 5 * cs.U[1]]), {b}, offset=np.array([-0.5, 0.0]) * cs.U)
    w.reaction = w.motion(delta)[1]
    path = [space.classify(*w.observe()).name]
    assert path[0].endswith("B")  # pressed on the wall
    for _ in range(400):
        w.step(space.dirs.vectors[j], 0.02 * cs.U[1])
        got = space.classify(*w.observe())
        if got is not None and got.name != path[-1]:
            path.append(got.name)
    assert space.state(path[-1]).goal and path[-1].endswith("D") and w.contacts == {b, d}
    assert all(space.successors(x).get(y, np.zeros(1, bool))[j] if y in space.successors(x) else False
               for x, y in zip(path[:-1], path[1:])), path


def test_with_a_turn_the_central_direction_turns_least_among_the_wide_ones():
    """A set that is wide along a turn: the plain central direction (largest margin) turns the part a
    lot; with the dof marked rotational the direction returned keeps at least half that margin and
    turns less, and with no rotational dof the answer is the plain one, bit for bit."""
    from pfplan.directions import candidate_directions
    from pfplan.operator_sets import TURN_MARGIN_FRACTION, central_direction

    dirs = candidate_directions(3, 360)
    D = dirs.vectors
    aim = np.array([0.3, -0.3, -0.9]) / np.linalg.norm([0.3, -0.3, -0.9])  # mostly a turn
    mask = D @ aim >= np.cos(np.radians(50))
    plain, plain_margin = central_direction(dirs, mask)
    assert np.array_equal(plain, central_direction(dirs, mask, (False, False, False))[0])
    turn, margin = central_direction(dirs, mask, (False, False, True))
    assert mask[dirs.nearest(turn)[0]]
    assert margin >= TURN_MARGIN_FRACTION * plain_margin - 1e-9
    assert abs(turn[2]) < abs(plain[2]) - 0.1
    # no direction of the set with that much margin turns less
    inside = np.flatnonzero(mask)
    outside = np.flatnonzero(~mask)
    m = np.arccos(np.clip(np.max(D[inside] @ D[outside].T, axis=1), -1, 1))
    wide = inside[m >= TURN_MARGIN_FRACTION * plain_margin - 1e-12]
    assert abs(turn[2]) <= np.min(np.abs(D[wide, 2])) + 1e-3


def test_force_within_on_some_rows_answers_as_on_all_rows_there():
    """The operators ask a damper table's force test only on the rows the rest of a rule leaves;
    those rows' answers are the whole product's, also for an angle at the slack itself (decided
    as a whole there)."""
    from pfplan.damper_motion import DamperMotion

    rng = np.random.default_rng(3)
    M = 400
    F = rng.normal(size=(M, 3))
    F[rng.random(M) < 0.2] = 0.0  # some directions push nothing
    region = rng.normal(size=(30, 3))
    region /= np.linalg.norm(region, axis=1, keepdims=True)
    slack = 0.3
    # one reaction exactly at the slack from a region direction (an edge case for the rounding)
    axis = np.cross(region[0], [0.0, 0.0, 1.0])
    axis /= np.linalg.norm(axis)
    F[7] = 2.0 * (np.cos(slack) * region[0] + np.sin(slack) * np.cross(axis, region[0]))

    def table():
        return DamperMotion(V=np.ones((M, 3)), F=F, vnorm=np.ones(M), fnorm=np.linalg.norm(F, axis=1),
                       kept_hypothesis=-np.ones(M, int), by_kept={})

    whole = table().force_within("c", region, slack)
    assert whole.any() and not whole.all()
    lazy = table()
    for k in range(6):  # growing, overlapping row sets, as the rules of several states ask them
        rows = rng.random(M) < 0.1 * (k + 1)
        rows[7] = k == 3
        got = lazy.force_within("c", region, slack, rows)
        assert np.array_equal(got, whole & rows)
    assert np.array_equal(lazy.force_within("c", region, slack), whole)
