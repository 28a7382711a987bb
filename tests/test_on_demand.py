"""The on-demand partition (pfplan/on_demand, DESIGN.md §11) against the dense method.

The on-demand method explores from the start region: its states are the SPs connected to the
start through cells of non-empty label (each whole). So it is compared with the dense method
*restricted to those SPs*, and the test also checks that they hold every state the dense
CGraph reaches from the initial states (on the shipped tasks that is all of them).
"""

from __future__ import annotations

import json
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pfplan import cli
from pfplan.errors import TaskError, UnsupportedTaskError
from pfplan.families import family
from pfplan.on_demand.exploration import Exploration
from pfplan.pipeline import analyse, planning_method, solve
from pfplan.plan_io import read_plan
from pfplan.solution import soundness
from pfplan.spec import load_task, task_from_dict
from pfplan.state_space import StateSpace
from conftest import analysis, on_demand, state_signature

ROOT = Path(__file__).resolve().parents[1]
TASKS_2D = ["block_corner_2d", "peg_hole_2d", "chamfer_slot_2d"]
TASKS = TASKS_2D + [pytest.param("block_corner_3d", marks=pytest.mark.slow)]


_ANALYSES: dict = {}


def on_demand_analysis(name: str):
    """The on-demand analysis of a shipped task (built once per test session)."""
    if name not in _ANALYSES:
        _ANALYSES[name] = analyse(on_demand(load_task(ROOT / "tasks" / f"{name}.yaml")))
    return _ANALYSES[name]


@pytest.mark.parametrize("name", TASKS)
def test_on_demand_states_and_cgraph_equal_the_dense_ones(name):
    dense = analysis(str(ROOT / "tasks" / f"{name}.yaml"))
    mine = on_demand_analysis(name)
    assert mine.method == "on-demand" and dense.method == "dense"
    explored = {s.name for s in mine.partition.states}
    # every state the dense CGraph reaches from the initial states was explored
    reach = set()
    for s0 in dense.space.initial_states():
        reach |= nx.node_connected_component(dense.cgraph, s0)
    assert reach <= explored
    ours, theirs = state_signature(mine), state_signature(dense, explored)
    assert len(ours) == len(theirs) and ours.number_of_edges() == theirs.number_of_edges()
    assert nx.is_isomorphic(ours, theirs, node_match=lambda a, b: a == b)
    # the same names too: the surfaces are lettered as the dense method letters them
    assert set(ours.nodes) == set(theirs.nodes)
    assert {frozenset(e) for e in ours.edges} == {frozenset(e) for e in theirs.edges}
    assert mine.space.initial_states() == dense.space.initial_states()


@pytest.mark.parametrize("name", TASKS)
def test_the_planner_finds_a_sound_plan_on_the_on_demand_states(name):
    mine = on_demand_analysis(name)
    sol = solve(mine)
    assert soundness(mine.space, sol) == []
    assert set(sol.goals) and set(sol.goals) <= mine.space.goal_states()
    assert set(sol.initial) == set(mine.space.initial_states()) <= set(sol.states)
    # the plan need not equal the dense plan: the dense surfaces' normals carry the rounding of a
    # finite-difference Jacobian (1e-11 on the chamfer), and the planner's ties may break otherwise


def _model(name: str):
    """An exploration's contact model with discovery over the whole workspace."""
    ex = Exploration(load_task(ROOT / "tasks" / f"{name}.yaml"))
    ws = np.asarray(ex.task.workspace)
    ex.discovery.cover(ws[:, 0] - 3 * ex.U, ws[:, 1] + 3 * ex.U)
    ex.model.refresh()
    return ex, ex.model


@pytest.fixture(scope="module", params=["peg_hole_2d", "chamfer_slot_2d"])
def peg_model(request):
    """A slot with square edges, and one with slanted chamfer surfaces."""
    return _model(request.param)


def _points(task, ex):
    ws = np.asarray(task.workspace)
    return st.tuples(*[st.floats(float(lo), float(hi)) for lo, hi in ws]).map(np.array)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_lp_label_equals_the_grown_sets_label(peg_model, data):
    """Both decide the same, and the box distance agrees (<= 1 exactly when the box meets), except
    within 1e-6 U of the box's boundary, where the LP solver's tolerance decides."""
    ex, model = peg_model
    q = data.draw(_points(ex.task, ex))
    grown = model.labels(q[None])[0]
    for h in range(len(model.hypotheses)):
        d = model.box_distance(q, h)
        if abs(d - 1.0) <= 1e-6:
            continue
        assert model.meets(q, h) == bool(grown[h]) == (d <= 1.0), (q, h, d)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_exact_label_equals_the_dense_label_away_from_the_box_boundary(peg_model, data):
    """The dense label is decided on samples of the C-surfaces; a box that misses or meets a
    hypothesis by more than 2% of U gets the same answer from both."""
    ex, model = peg_model
    dense = analysis(ex.task.source)
    cs = dense.cs
    q = data.draw(_points(ex.task, ex))
    ours = ex.contact_space()
    names = [h.name for h in ours.hypotheses]
    assert names == [h.name for h in cs.hypotheses]
    margins = [model.box_distance(q, h) for h in range(len(model.hypotheses))]
    if any(abs(d - 1.0) < 0.02 for d in margins):
        return
    assert int(ours.labels(q[None])[0]) == int(cs.labels(q[None])[0])


def test_a_configuration_whose_box_meets_a_surface_is_labelled_with_it(peg_model):
    """Independent of the dense method: a box centred 0.9 U off a C-surface sample meets it, one
    1.1 U off along the surface normal (dof units) does not meet that surface (axis-aligned
    surfaces; a slanted one is reached diagonally)."""
    ex, model = peg_model
    cs = ex.contact_space()
    for k, s in enumerate(cs.surfaces):
        h = cs.index(s.letter)
        q0 = s.points[len(s.points) // 2]
        normal = s.normal / cs.scales
        axis = int(np.argmax(np.abs(normal)))
        if abs(normal[axis]) < 1 - 1e-9:
            continue  # slanted: the box reaches it diagonally
        step = np.zeros_like(q0)
        step[axis] = np.sign(normal[axis]) * ex.U[axis]
        assert cs.labels((q0 + 0.9 * step)[None])[0] >> h & 1
        assert not cs.labels((q0 + 1.1 * step)[None])[0] >> h & 1


def test_planning_method_is_read_checked_and_chosen():
    doc = yaml.safe_load((ROOT / "tasks" / "block_corner_2d.yaml").read_text())
    assert planning_method(task_from_dict(doc)) == "dense"  # auto: 2 dofs, the grid fits
    doc["planning"] = {"method": "on-demand"}
    assert planning_method(task_from_dict(doc)) == "on-demand"
    doc["planning"] = {"method": "lazy"}
    with pytest.raises(TaskError, match=r"planning.method: expected one of dense, on-demand, auto, got 'lazy'"):
        task_from_dict(doc)


def test_on_demand_refuses_rotations_other_than_one_turn_or_all_six_with_the_reason():
    doc = yaml.safe_load((ROOT / "tasks" / "peg_hole_6dof.yaml").read_text())
    keep = [0, 1, 2, 5]  # x y z rz: four dofs
    doc["dofs"] = [doc["dofs"][i] for i in keep]
    for key in ("configuration", "spread"):
        doc["start"][key] = [doc["start"][key][i] for i in keep]
    doc["uncertainty"]["position"] = [doc["uncertainty"]["position"][i] for i in keep]
    doc["workspace"] = {k: v for k, v in doc["workspace"].items() if k in doc["dofs"]}
    doc["planning"] = {"method": "on-demand"}
    with pytest.raises(UnsupportedTaskError, match="handles rotations as two translations and one turn, or all six"):
        analyse(task_from_dict(doc))


def test_on_demand_refuses_a_six_dof_cylinder_with_the_reason():
    """Six dofs take box and convex parts (one C-obstacle polytope per part); a goal region is planned
    (pfplan/on_demand/six_dof_goals.py), a cylinder peg is refused, naming it."""
    doc = yaml.safe_load((ROOT / "tasks" / "peg_hole_6dof.yaml").read_text())
    doc["moving"] = {"name": "pin", "shape": "cylinder", "size": [0.006, 0.025], "position": [0.0, 0.0, 0.0125]}
    with pytest.raises(UnsupportedTaskError, match=r"handles box and convex parts only \(pin\)"):
        analyse(task_from_dict(doc))


def test_plan_prints_the_method_and_writes_it_to_the_plan(tmp_path, capsys):
    doc = yaml.safe_load((ROOT / "tasks" / "block_corner_2d.yaml").read_text())
    doc["planning"] = {"method": "on-demand"}
    path = tmp_path / "corner.yaml"
    path.write_text(yaml.safe_dump(doc))
    out = tmp_path / "plan.json"
    assert cli.main(["plan", str(path), "-o", str(out), "--quiet", "--no-cache"]) == 0
    text = capsys.readouterr().out
    assert "method: on-demand; explored" in text
    plan = json.loads(out.read_text())
    assert plan["method"] == "on-demand" and plan["explored"]["cells"] > 0
    assert len(plan["states"]) == 9 and len(plan["cgraph"]) == 13  # the paper's corner
    assert read_plan(out, load_task(path)).to_document() == plan  # the fields read back as written


@settings(max_examples=60, deadline=None, derandomize=True)
@given(name=st.sampled_from(["peg_hole_2d", "chamfer_slot_2d"]), k=st.integers(0, 10_000),
       u=st.floats(-0.95, 0.95), v=st.floats(-0.95, 0.95), push=st.floats(1.0, 10.0))
def test_a_true_contact_measured_within_u_classifies_to_a_state_holding_it(name, k, u, v, push):
    """The invariant the executor relies on, on the on-demand space: the part on C-surface s at a
    sampled configuration, pressed along its normal, measured off by less than U, falls in a
    force state whose hypotheses hold s (or a formation of s)."""
    an = on_demand_analysis(name)
    assert isinstance(an.space, StateSpace)
    cs = an.cs
    surface = cs.surfaces[k % len(cs.surfaces)]
    q_true = surface.points[(k // len(cs.surfaces)) % len(surface.points)]
    q_hat = q_true + np.array([u, v]) * cs.U
    ws = np.asarray(an.task.workspace)
    if np.any(q_hat < ws[:, 0]) or np.any(q_hat > ws[:, 1]):
        return  # measured outside the workspace: no state to find
    s = an.space.classify(q_hat, push * surface.normal)
    assert s is not None and not s.null_force
    assert any(surface.letter in cs.hypotheses[h].name for h in s.hypotheses), (s.name, surface.letter)


def test_on_demand_refuses_a_mesh_part_with_the_reason():
    task = on_demand(load_task(ROOT / "tasks" / "mesh_peg_hole.yaml"))
    with pytest.raises(UnsupportedTaskError, match="on-demand handles box and convex parts only"):
        analyse(task)


@pytest.mark.parametrize("doc", family(seed=20261215, slots=2, corners=1), ids=lambda d: d["name"])
def test_on_demand_equals_dense_on_generated_slots_and_slanted_corners(doc):
    """Tasks the method was not tuned on (pfplan.families: random slots with chamfers and steps,
    corners with slanted walls)."""
    task = task_from_dict(doc)
    dense, mine = analyse(task), analyse(on_demand(task))
    explored = {s.name for s in mine.partition.states}
    assert nx.is_isomorphic(state_signature(mine), state_signature(dense, explored), node_match=lambda a, b: a == b)
    reach = set()
    for s0 in dense.space.initial_states():
        reach |= nx.node_connected_component(dense.cgraph, s0)
    assert reach <= explored
