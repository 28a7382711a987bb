"""The rotating tasks planned on demand, and the on-demand states against the dense ones with a turn (issue 9).

Slow: each analyses the fixture tests/data/rotation/block_corner_rz.yaml or a shipped rotating peg on demand
(tests/test_on_demand_rotation.py has the slices' own tests). The comparison is by feature-pair names
(pfplan/partition_census.py: the two methods' letters differ where two surfaces' means tie); both
comparisons are strict expected failures, with the reasons measured by bench/on_demand_vs_dense.py.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from conftest import on_demand
from pfplan.pipeline import analyse, solve
from pfplan.solution import soundness
from pfplan.spec import load_task

ROOT = Path(__file__).resolve().parents[1]
FIXTURE = ROOT / "tests" / "data" / "rotation" / "block_corner_rz.yaml"

_ANALYSES: dict = {}


def _analysis(path: Path):
    if path not in _ANALYSES:
        _ANALYSES[path] = analyse(on_demand(load_task(path)))
    return _ANALYSES[path]


@pytest.mark.slow
@pytest.mark.parametrize("path", [FIXTURE] + [ROOT / "tasks" / f"{n}.yaml"
                                             for n in ("peg_hole_3dof", "peg_hole_ry", "peg_tilt_3dof")],
                         ids=lambda p: p.stem)
def test_a_rotating_task_plans_soundly_on_demand(path):
    mine = _analysis(path)
    assert mine.method == "on-demand"
    sol = solve(mine)
    assert soundness(mine.space, sol) == []
    assert set(sol.goals) and set(sol.goals) <= mine.space.goal_states()
    assert set(sol.initial) == set(mine.space.initial_states()) <= set(sol.states)


def _census_graphs(closure: bool):
    """The fixture's CGraph by the dense and the on-demand method, by feature-pair names
    (:mod:`pfplan.partition_census`), the states of one SP and one force label as one node."""
    from pfplan.partition_census import quotient, summary

    dense, mine = analyse(load_task(FIXTURE)), _analysis(FIXTURE)
    ours = quotient(summary(mine, closure))
    assert ours.number_of_nodes() == len(mine.partition.states)  # on demand, every state is its own node
    return quotient(summary(dense, closure)), ours


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="as measured on 2026-12-24 (bench/on_demand_vs_dense.py, BENCHMARKS.md): "
                   "on-demand 51 states / 157 edges; main's dense 79 / 269, its formations projected on flat planes; "
                   "the exact formations of branch ref8d give 65 / 226 with the same 13 SP labels, but 33 of their "
                   "40 hypotheses lie on 2 sets (every pair and triple of the block flush in the corner at q = 0, "
                   "the flush floor's and wall's pairs on their lines) with partial normal cones, which split the "
                   "corner SP's 5 force states into 19; one hypothesis per set they are isomorphic (the next test)")
def test_on_demand_states_equal_the_dense_ones_with_a_rotation():
    """The acceptance test of issue 9 with a turn: the two methods' states and CGraphs isomorphic, every state
    with the same SP label and force label by feature pairs (the letters differ where two surfaces' means tie)."""
    from pfplan.partition_census import same_graph

    theirs, ours = _census_graphs(closure=False)
    assert (len(ours), ours.number_of_edges()) == (len(theirs), theirs.number_of_edges())
    assert same_graph(ours, theirs)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="main's dense formations are projected on flat planes and miss the turned "
                   "corners' formation (lower-right on the floor, lower-left on the wall) in 3 SP labels "
                   "(tests/test_rotation_partition.py): 75 states / 248 edges one per set, against 51 / 157. With the "
                   "exact formations of branch ref8d it passes (51 / 157, isomorphic; bench/on_demand_vs_dense.py "
                   "--closure, 2026-12-24): when they land, this expected failure goes")
def test_on_demand_states_equal_the_dense_ones_one_hypothesis_per_set():
    """As the test above with every hypothesis named by the contacts that hold on all of its set
    (:func:`pfplan.partition_census.closures`) and the dense states of one SP and one such force label as one
    state: what the dense method's separate hypotheses of one set (each with part of the set's normals) add
    is left out, the rest must agree."""
    from pfplan.partition_census import same_graph

    theirs, ours = _census_graphs(closure=True)
    assert (len(ours), ours.number_of_edges()) == (len(theirs), theirs.number_of_edges())
    assert same_graph(ours, theirs)
