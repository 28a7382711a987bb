"""The on-demand labels with a rotational dof (pfplan/on_demand/curved.py, DESIGN.md §11).

On the rotating fixture tests/data/rotation/block_corner_rz.yaml (x y rz): the sequential-LP +
Gauss-Newton label agrees with an exact check (scipy's SLSQP minimising and maximising the exact
``g`` over the box), and, in the slow run, the on-demand states and CGraph against the dense ones.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from pfplan.errors import UnsupportedTaskError
from pfplan.on_demand.curved import CurvedModel
from pfplan.on_demand.exploration import Exploration
from pfplan.pipeline import analyse, check_supported
from pfplan.spec import load_task

ROOT = Path(__file__).resolve().parents[1]
FIXTURE = ROOT / "tests" / "data" / "rotation" / "block_corner_rz.yaml"


def _on_demand(task):
    return dataclasses.replace(task, planning=dataclasses.replace(task.planning, method="on-demand"))


@pytest.fixture(scope="module")
def turned_model():
    task = _on_demand(load_task(FIXTURE))
    # a lattice of one grid cell (the fixture's default is half a cell: 8x the FCL queries)
    ex = Exploration(dataclasses.replace(task, planning=dataclasses.replace(task.planning, surface_step=1.0)))
    ws = np.asarray(ex.task.workspace)
    lo = ws[:, 0]
    hi = np.where(np.arange(len(lo)) < 2, lo + 0.4 * (ws[:, 1] - lo), ws[:, 1])  # near the corner
    ex.discovery.cover(lo - 3 * ex.U, hi + 3 * ex.U)
    ex.model.refresh()
    assert isinstance(ex.model, CurvedModel)
    return ex, ex.model


def exact_meets(model: CurvedModel, q_hat: np.ndarray, h: int, widen: float) -> bool:
    """Whether the box ``q_hat ± widen U`` meets ``C_h``, on the exact ``g`` by SLSQP from the box's
    centre and corners: for one surface, min and max of its ``g`` over the box (within one of
    ``C_h``'s choices of the other contacts' signs, :meth:`CurvedModel._choices`) bracket 0; for a formation,
    the least sum of its ``g_k^2`` there is 0."""
    every = model.surfaces
    members = model.hypotheses[h].surfaces
    U = model.U
    bounds = [(-widen, widen)] * len(U)
    q_of = lambda z: q_hat + U * np.asarray(z)  # noqa: E731
    g = [lambda z, j=j: every[j].contact.g(q_of(z)) / float(np.max(U)) for j in range(len(every))]
    starts = [np.zeros(len(U))] + [0.9 * widen * np.array(c) for c in ((1, 1, 1), (-1, -1, -1), (1, -1, 1), (-1, 1, -1))]
    for le, ge in model._choices(members):
        cons = [{"type": "ineq", "fun": lambda z, j=j: -g[j](z)} for j in le]
        cons += [{"type": "ineq", "fun": lambda z, j=j: g[j](z)} for j in ge]

        def feasible(z):
            return (all(c["fun"](z) >= -1e-9 for c in cons) and np.all(np.abs(z) <= widen + 1e-9))

        if len(members) == 1:
            k = members[0]
            lo, hi = np.inf, -np.inf
            for z0 in starts:
                for sign in (1.0, -1.0):
                    r = minimize(lambda z: sign * g[k](z), z0, method="SLSQP", bounds=bounds, constraints=cons,
                                 options={"ftol": 1e-14, "maxiter": 200})
                    if feasible(r.x):
                        v = g[k](r.x)
                        lo, hi = min(lo, v), max(hi, v)
            if lo <= 0.0 <= hi:
                return True
        else:
            for z0 in starts:
                r = minimize(lambda z: sum(g[k](z) ** 2 for k in members) * 1e6, z0, method="SLSQP", bounds=bounds,
                             constraints=cons, options={"ftol": 1e-20, "maxiter": 300})
                if feasible(r.x) and max(abs(g[k](r.x)) for k in members) < 1e-9:
                    return True
    return False


@settings(max_examples=8, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_the_lp_newton_label_agrees_with_an_exact_check_at_random_boxes(turned_model, data):
    """Away from the box's boundary (the exact check run on the box shrunk and grown by 1%): a box
    that surely meets ``C_h`` is labelled with ``h``, one that surely misses is not. Boxes are drawn
    near the corner, where every surface and formation is within reach."""
    ex, model = turned_model
    ws = np.asarray(ex.task.workspace)
    q = np.array([data.draw(st.floats(float(lo), float(lo + 0.4 * (hi - lo)) if i < 2 else float(hi)))
                  for i, (lo, hi) in enumerate(ws)])
    checked = 0
    for h in range(len(model.hypotheses)):
        mine = model.meets(q, h)
        if exact_meets(model, q, h, 0.99):
            assert mine, (q, h, model.hypotheses[h].keys)
            checked += 1
        elif not exact_meets(model, q, h, 1.01):
            assert not mine, (q, h, model.hypotheses[h].keys)
            checked += 1
    assert checked >= len(model.hypotheses) - 2  # only a box near a boundary is skipped
    assert model.fcl_disagreements == 0


def test_every_formation_point_lies_on_its_surfaces_and_fcl_agrees(turned_model):
    ex, model = turned_model
    assert any(len(h.surfaces) == 2 for h in model.hypotheses)
    for hyp in model.hypotheses:
        if len(hyp.surfaces) < 2:
            continue
        for q in hyp.points[:: max(1, len(hyp.points) // 4)]:
            assert max(abs(model.surfaces[k].contact.g(q)) for k in hyp.surfaces) < 1e-11
        assert model._verified(hyp.middle if len(hyp.points) == 1 else hyp.points[0], hyp.surfaces)


def test_on_demand_accepts_three_dofs_with_a_rotation_and_refuses_more():
    check_supported(_on_demand(load_task(FIXTURE)))  # no error
    with pytest.raises(UnsupportedTaskError, match="handles rotations up to 3 dofs"):
        check_supported(_on_demand(load_task(ROOT / "tasks" / "peg_hole_6dof.yaml")))


def _signature(an, names=None) -> nx.Graph:
    part = an.partition
    g = nx.Graph()
    for s in part.states:
        if names is None or s.name in names:
            g.add_node(s.name, null=s.null_force, goal=s.goal, hyps=tuple(sorted(part.hypothesis_names(s))))
    g.add_edges_from((a, b) for a, b in an.cgraph.edges() if a in g and b in g)
    return g


@pytest.mark.slow
def test_on_demand_states_and_cgraph_equal_the_dense_ones_with_a_rotation():
    task = load_task(FIXTURE)
    dense, mine = analyse(task), analyse(_on_demand(task))
    explored = {s.name for s in mine.partition.states}
    ours, theirs = _signature(mine), _signature(dense, explored)
    assert (len(ours), ours.number_of_edges()) == (len(theirs), theirs.number_of_edges())
    assert nx.is_isomorphic(ours, theirs, node_match=lambda a, b: a == b)
