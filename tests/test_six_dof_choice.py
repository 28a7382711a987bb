"""The six-dof operator choice (issue 9): a solved state's set is kept when a later path meets it
(pfplan/planner.py, ``keep_solved``), and when no rank of directions is wide enough, the set nearest the
state's goal direction, with no tie left to the order of the components (pfplan/operator_choice.py,
``_fallback``). Seed 2 of the six-dof square-peg family: square-peg-005's null state ``abcdO_39`` at the
hole's mouth took the sideways command of whichever chamfer contact state was planned through it last
(main -y, with the one-cell SPs joined +y: the peg climbed the north chamfer and left the workspace)."""

from __future__ import annotations

import numpy as np
import pytest

from pfplan.operator_choice import _fallback


@pytest.fixture
def planned(reduced_cube_plan):
    return reduced_cube_plan


def _three(space):
    """Three candidate directions of ``space``: two of one angle to their bisector (a mirror pair about it) and
    one nearer it than either."""
    D = space.dirs.vectors
    j = 0
    cos = D @ D[j]
    k = int(np.flatnonzero((cos < 0.5) & (cos > -0.5))[0])
    g = (D[j] + D[k]) / np.linalg.norm(D[j] + D[k])
    near = int(np.argmax(D @ g))
    assert near not in (j, k) and D[near] @ g > D[j] @ g + 1e-6
    return j, k, near, g


def test_the_six_dof_fallback_keeps_the_component_nearest_the_goal_direction_in_any_order(planned):
    an, _ = planned
    space = an.space
    j, k, near, g = _three(space)
    key = np.zeros(len(space.dirs.vectors), int)
    comps = [np.array([j]), np.array([near]), np.array([k])]
    for order in (comps, comps[::-1], comps[1:] + comps[:1]):
        assert list(_fallback(space, "s", order, key, g)) == [near]


def test_a_mirror_tie_goes_to_the_better_ranked_then_to_the_lower_index_whatever_the_order(planned):
    an, _ = planned
    space = an.space
    j, k, _, g = _three(space)
    assert abs(space.dirs.vectors[j] @ g - space.dirs.vectors[k] @ g) < 1e-9
    key = np.zeros(len(space.dirs.vectors), int)
    pair = [np.array([j]), np.array([k])]
    assert list(_fallback(space, "s", pair, key, g)) == [min(j, k)]
    assert list(_fallback(space, "s", pair[::-1], key, g)) == [min(j, k)]
    key[min(j, k)] = 1  # the lower index ranked worse: the other one
    assert list(_fallback(space, "s", pair[::-1], key, g)) == [max(j, k)]
    assert list(_fallback(space, "s", pair, key, None)) == [pair[0][0]]  # no goal direction: the widest, first


def test_six_dof_paths_keep_the_sets_of_the_solved_states_they_meet(planned, monkeypatch):
    """Every set the planner gives a state it had solved is a narrowing of its earlier one (a cut of a dead
    branch), never a new choice of a later path's run."""
    import pfplan.planner as planner
    from pfplan.pipeline import solve
    from pfplan.solution import soundness

    an, _ = planned
    given: dict = {}
    rechosen = []
    orig = planner._Solved.set

    def record(self, name, mask):
        old = given.setdefault(id(self), {}).get(name)
        if old is not None and (mask & ~old).any():
            rechosen.append(name)
        given[id(self)][name] = mask
        orig(self, name, mask)

    monkeypatch.setattr(planner._Solved, "set", record)
    sol = solve(an)
    assert soundness(an.space, sol) == [] and set(sol.goals)
    assert rechosen == []


@pytest.mark.slow
def test_the_null_state_at_square_peg_005s_mouth_commands_the_insertion():
    """square-peg-005 of seed 2 (an 11.83 mm peg, a 0.69 mm chamfer, U = 0.48 mm): ``abcdO_39``, over the hole
    at the mouth with nine sound directions, commands -z (main: -y; with only the one-cell SPs joined: +y). About
    two minutes of planning."""
    from pfplan.pipeline import analyse, solve
    from pfplan.six_dof_families import family
    from pfplan.solution import soundness
    from pfplan.spec import task_from_dict

    task = task_from_dict(dict(family(2, 8)[5]))
    an = analyse(task)
    sol = solve(an)
    assert soundness(an.space, sol) == [] and set(sol.goals)
    assert np.allclose(sol.operators["abcdO_39"].central, [0, 0, -1, 0, 0, 0], atol=1e-6)
