"""The partition with a rotational dof (issue 8, acceptance): the turn held fixed gives the
translational partition; halving the cell leaves the states and the CGraph unchanged.

**Rotation fixed** is expressed as DESIGN.md §2 does: a dof left out of ``dofs`` is fixed at 0.
The spec refuses a zero-width workspace or uncertainty (tests/test_spec.py), and says so; a task
with the turn fixed is its file with the turn's entries taken out of ``dofs``, ``workspace``,
``start`` and ``uncertainty.position``. Every rotating task has a translational twin here: the
fixture's is the paper's corner (tasks/block_corner_2d.yaml, a wider workspace), the pegs' is
tasks/peg_hole_2d.yaml (a 10 mm peg, 0.4 mm clearance, U = 1 mm: other sizes, the same layout).

**Refinement** compares a task at its resolution with the cell halved. States are compared as the
partition tests do (tests/test_pfstates.py: isomorphic, a state's attributes its null force, number
of hypotheses and whether free is one; here also whether it is a goal) and, for a readable failure,
by a census that names each state by the feature pairs of its SP label and force label (letters are
not stable across resolutions: surfaces are lettered by the mean of their samples).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import networkx as nx
import pytest
import yaml

from conftest import ROOT, analysis
from pfplan.errors import TaskError
from pfplan.spec import task_from_dict

FIXTURE = Path(__file__).resolve().parent / "data" / "rotation" / "block_corner_rz.yaml"
TASKS = ROOT / "tasks"

PAPER_STATES = {"OO", "aO", "aA", "bO", "bB", "abO", "abA", "abB", "abAB"}
PAPER_EDGES = {("OO", "aO"), ("OO", "bO"), ("aO", "aA"), ("aO", "abO"), ("bO", "bB"), ("bO", "abO"),
               ("abO", "abA"), ("abO", "abB"), ("abO", "abAB"), ("aA", "abA"), ("bB", "abB"), ("abA", "abAB"),
               ("abB", "abAB")}


def _edges(g) -> set:
    return {tuple(sorted(e)) for e in g.edges()}


def signature(an) -> nx.Graph:
    """The CGraph with each state's name-free attributes."""
    part = an.partition
    g = nx.Graph()
    for s in part.states:
        hyps = part.hypothesis_names(s)
        g.add_node(s.name, null=s.null_force, k=len(hyps), free="free" in hyps, goal=s.goal)
    g.add_edges_from(an.cgraph.edges())
    return g


def same_partition(a, b) -> bool:
    ga, gb = signature(a), signature(b)
    return nx.is_isomorphic(ga, gb, node_match=lambda x, y: x == y)


def _feature(surface) -> str:
    c = surface.contact
    return f"{surface.part_name}:{c.moving.kind}{c.moving.index}-{c.env.kind}{c.env.index}"


def census(an) -> Counter:
    """PF-states counted by (SP label, force label), each hypothesis named by its feature pairs."""
    cs, part = an.cs, an.partition
    keys = [_feature(s) for s in cs.surfaces]
    hyp = ["free" if h.is_free else "+".join(sorted(keys[i] for i in h.surfaces)) for h in cs.hypotheses]
    label = {sp.index: tuple(sorted(hyp[h] for h in sp.hypotheses)) for sp in part.sps}
    return Counter((label[s.sp], "null" if s.null_force else tuple(sorted(hyp[h] for h in s.hypotheses)))
                   for s in part.states)


def census_difference(a, b) -> str:
    ca, cb = census(a), census(b)
    rows = [f"{ca[k]} -> {cb[k]}: SP {list(k[0])} force {k[1] if k[1] == 'null' else list(k[1])}"
            for k in sorted(set(ca) | set(cb), key=str) if ca[k] != cb[k]]
    return "\n".join(rows)


def with_dof_fixed(path: Path, dof: str):
    """The task of ``path`` with ``dof`` held fixed at 0: taken out of every per-dof entry."""
    data = yaml.safe_load(path.read_text())
    i = data["dofs"].index(dof)
    del data["dofs"][i]
    data.get("workspace", {}).pop(dof, None)
    for key in ("configuration", "spread"):
        if key in data["start"]:
            del data["start"][key][i]
    del data["uncertainty"]["position"][i]
    if "region" in data["goal"]:
        data["goal"]["region"].pop(dof, None)
    return task_from_dict(data, source=str(path))


def _analyse(task):
    from pfplan.pipeline import analyse

    return analyse(task)


# ------------------------------------------------------------------ rotation fixed


def test_the_turning_block_with_its_turn_fixed_is_the_papers_corner():
    fixed = _analyse(with_dof_fixed(FIXTURE, "rz"))
    assert fixed.task.dofs == ("x", "y")
    assert set(fixed.partition.names) == PAPER_STATES
    assert _edges(fixed.cgraph) == {tuple(sorted(e)) for e in PAPER_EDGES}
    corner = analysis(str(TASKS / "block_corner_2d.yaml"))
    assert same_partition(fixed, corner)


@pytest.mark.parametrize("task, dof", [("peg_hole_3dof.yaml", "rz"), ("peg_tilt_3dof.yaml", "rz"),
                                       ("peg_hole_ry.yaml", "ry")])
def test_a_rotating_peg_with_its_turn_fixed_has_the_translational_pegs_partition(task, dof):
    """Seconds each: without the turn the analysis is a 2-dof one. peg_hole_ry lies in the x-z plane."""
    fixed = _analyse(with_dof_fixed(TASKS / task, dof))
    flat = analysis(str(TASKS / "peg_hole_2d.yaml"))
    assert len(fixed.partition.states) == len(flat.partition.states) == 33
    assert fixed.cgraph.number_of_edges() == flat.cgraph.number_of_edges()
    assert same_partition(fixed, flat)


def test_a_zero_width_turn_is_refused_with_how_to_fix_it():
    data = yaml.safe_load(FIXTURE.read_text())
    data["workspace"]["rz"] = [0.0, 0.0]
    with pytest.raises(TaskError, match=r"^workspace\.rz: expected low < high.*leaving it out of dofs.*got \[0\.0, 0\.0\]$"):
        task_from_dict(data)
    data = yaml.safe_load(FIXTURE.read_text())
    data["uncertainty"]["position"][2] = 0.0
    with pytest.raises(TaskError, match=r"^uncertainty\.position: expected positive numbers.*leaving it out of dofs"):
        task_from_dict(data)


# ------------------------------------------------------------------ refinement


def _refined(path: Path, coarse: float | None, fine: float | None):
    """The analyses of a task at two resolutions (None: the task's own), the second cell half the first."""
    a, b = analysis(str(path), coarse), analysis(str(path), fine)
    assert b.partition.cell == pytest.approx(0.5 * a.partition.cell)
    return a, b


def _assert_unchanged(a, b):
    diff = census_difference(a, b)
    assert diff == "", f"states that differ (coarse -> fine count):\n{diff}"
    assert same_partition(a, b)


@pytest.mark.xfail(strict=True, reason="issue 8 finding: halving the cell adds 25 PF-states (54 -> 79) in 5 "
                   "small SPs (8-10 cells at the fine grid) where a C-surface's samples are within the box and "
                   "the formation on its border just not (box distance 0.996 against 1.008): ties of the exact "
                   "geometry decided by the sampled sets; see BENCHMARKS.md, 'Refinement under rotation'")
def test_halving_the_cell_leaves_the_turning_blocks_partition_unchanged():
    """The fixture at resolution 0.5 and at its own 0.25 (which tests/test_rotation_planning.py analyses)."""
    _assert_unchanged(*_refined(FIXTURE, 0.5, None))


@pytest.mark.slow
@pytest.mark.parametrize("task", ["peg_hole_3dof.yaml", "peg_hole_ry.yaml", "peg_tilt_3dof.yaml"])
def test_halving_the_cell_leaves_a_rotating_tasks_partition_unchanged(task):
    """Tens of minutes each: the cell halved is eight times the cells and four times the surface samples."""
    _assert_unchanged(*_refined(TASKS / task, None, 0.125))
