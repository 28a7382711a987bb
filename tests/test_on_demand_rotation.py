"""The on-demand labels with a turn among the dofs (pfplan/on_demand/slices.py and slice_*.py, DESIGN.md §11).

On the rotating fixture tests/data/rotation/block_corner_rz.yaml (x y rz, a 40 mm block in a corner):
the vectorised constraints equal the one-pose ones and are affine in the translations at a fixed turn;
the contact formations found are the ones the geometry has (the block flush on the floor, flush on the
wall, flush in the corner, and turned with one corner on each); every configuration the slices hold
touches without penetrating, as FCL says; a label's witness lies in the box and on its surfaces; halving
the slices' spacing leaves the labels unchanged; the surfaces are lettered by their sets in the domain and
every cell has the label the closed form gives. The rotating tasks planned on demand and the comparison
with the dense method's states: tests/test_on_demand_rotation_plans.py.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

from conftest import on_demand
from pfplan.errors import UnsupportedTaskError
from pfplan.on_demand.exploration import Exploration
from pfplan.on_demand.slices import SliceModel
from pfplan.pipeline import check_supported
from pfplan.spec import load_task

ROOT = Path(__file__).resolve().parents[1]
FIXTURE = ROOT / "tests" / "data" / "rotation" / "block_corner_rz.yaml"


def _explorer(sub: int = 8) -> Exploration:
    task = on_demand(load_task(FIXTURE))
    # a lattice of one grid cell (the fixture's default is half a cell: 8x the FCL queries)
    task = dataclasses.replace(task, planning=dataclasses.replace(task.planning, surface_step=1.0))
    ex = Exploration(task)
    ex.model = SliceModel(ex.discovery, ex.model.domain, ex.origin, ex.cell, sub=sub)
    return ex


@pytest.fixture(scope="module")
def turned():
    """The fixture's model with discovery round the corner (the lower 40 % of x and y, every turn)."""
    ex = _explorer()
    ws = np.asarray(ex.task.workspace)
    lo = ws[:, 0]
    hi = np.where(np.arange(3) < 2, lo + 0.4 * (ws[:, 1] - lo), ws[:, 1])
    ex.discovery.cover(lo - 3 * ex.U, hi + 3 * ex.U)
    ex.model.refresh()
    ex.model.finish(ex.discovery.step)
    return ex, ex.model, lo, hi


def _corner_cells(ex, lo, hi, k: int, seed: int) -> np.ndarray:
    """``k`` grid cell centres drawn in the corner region (seeded)."""
    rng = np.random.default_rng(seed)
    idx_lo = np.ceil((lo - ex.origin) / ex.cell).astype(int)
    idx_hi = np.floor((hi - ex.origin) / ex.cell).astype(int)
    idx = rng.integers(idx_lo, idx_hi + 1, size=(k, 3))
    return ex.origin + idx * ex.cell


def _feature_names(ex, model) -> list[str]:
    """The model's lettered C-surfaces (its ``order``) by feature pair, ``part:moving-env``."""
    out = []
    for k in model.order:
        part, mov, env = model.surfaces[k].key
        out.append(f"{ex.task.environment[part].name}:{mov.kind}{mov.index}-{env.kind}{env.index}")
    return out


def _closed_form_order(domain: np.ndarray) -> list[str]:
    """The fixture's C-surfaces in the documented order (DESIGN.md §3: by part, then the mean configuration of
    the set in the domain, first dof first, a tie left to the next dof), from ``CLOSED_FORM``: each set is the
    other translation's range ``[max(lower(t), domain), domain]`` at each turn t, weighted by its length."""
    from test_rotation_partition import CLOSED_FORM

    t_all = np.linspace(domain[2, 0], domain[2, 1], 20001)
    rows = []
    for key, (axis, sign, fixed, lower) in CLOSED_FORM.items():
        t = np.array([0.0]) if sign == 0 else t_all[np.sign(t_all) == sign]
        free, held = (0, 1) if axis == "x" else (1, 0)
        lo, hi = np.maximum(lower(t), domain[free, 0]), np.full(len(t), domain[free, 1])
        w = np.maximum(hi - lo, 0.0)
        mean = np.zeros(3)
        mean[free], mean[held], mean[2] = (np.average(v, weights=w) for v in (0.5 * (lo + hi), fixed(t), t))
        rows.append((key.split(":")[0] != "floor", *np.round(mean, 9), key))
    return [r[-1] for r in sorted(rows)]


def test_the_surfaces_are_lettered_by_their_sets_in_the_domain(turned):
    """The letters follow the documented order over each C-surface's set in the domain (as the closed form
    has it), not over the samples discovery happened to take (it samples blocks past the domain, and only
    those the exploration asked for: here the corner's 40 %, then the whole workspace). By those samples the
    whole workspace's letters began with the floor's lower-right corner, not its flush face."""
    ex, model, lo, hi = turned
    expected = _closed_form_order(model.domain)
    assert _feature_names(ex, model) == expected
    whole = _explorer()  # discovery over the whole workspace (and 3 U round it), as a full exploration has it
    ws = np.asarray(whole.task.workspace)
    whole.discovery.cover(ws[:, 0] - 3 * whole.U, ws[:, 1] + 3 * whole.U)
    whole.model.refresh()
    assert _feature_names(whole, whole.model) == expected


def test_g_many_equals_g_at_every_pose(turned):
    ex, model, lo, hi = turned
    rng = np.random.default_rng(3)
    Q = lo + rng.random((40, 3)) * (hi - lo)
    for c in model.surfaces:
        one = np.array([c.contact.g(q) for q in Q])
        assert np.allclose(c.contact.g_many(Q), one, atol=1e-15, rtol=0)


def test_at_a_fixed_turn_every_constraint_is_affine_in_the_translations(turned):
    ex, model, lo, hi = turned
    rng = np.random.default_rng(4)
    Q = lo + rng.random((30, 3)) * (hi - lo)
    A, B = model.forms(Q[:, model.r])
    for j, c in enumerate(model.rows):
        assert np.allclose(np.einsum("ki,ki->k", A[:, j], Q[:, model.t]) + B[:, j], c.g_many(Q),
                           atol=1e-15, rtol=0)


def test_the_formations_are_the_ones_the_corner_has(turned):
    """Four surfaces of one block corner each (a corner on the floor or on the wall, turned); the block
    flush on the floor (turn 0, y = 0) with its two corners' contacts and the flush face's; flush on the
    wall (x = 0); flush in the corner, every contact at q = 0 alone; turned with a corner on each part,
    once each way."""
    ex, model, lo, hi = turned
    parts = lambda h: {model.surfaces[k].part for k in h.surfaces}  # noqa: E731
    singles = [h for h in model.hypotheses if len(h.surfaces) == 1]
    assert len(singles) == 4 and sorted(len(parts(h)) for h in singles) == [1, 1, 1, 1]
    assert {model.surfaces[h.surfaces[0]].contact.moving.kind for h in singles} == {"edge"}
    every = [h for h in model.hypotheses if len(h.surfaces) == len(model.surfaces)]
    assert len(every) == 1 and np.allclose(every[0].points, 0.0, atol=1e-12)
    flush = [h for h in model.hypotheses if len(h.surfaces) == 3 and len(parts(h)) == 1]
    assert len(flush) == 2
    for h in flush:
        assert np.allclose(h.points[:, 2], 0.0, atol=1e-12)
        part = parts(h).pop()
        coord = 1 if ex.task.environment[part].name == "floor" else 0
        assert np.allclose(h.points[:, coord], 0.0, atol=1e-12)
        assert np.ptp(h.points[:, 1 - coord]) > 0.01  # a line along the part
    turned_pairs = [h for h in model.hypotheses if len(h.surfaces) == 2]
    assert len(turned_pairs) == 2 and all(len(parts(h)) == 2 for h in turned_pairs)
    assert sorted(np.sign(np.median(h.points[:, 2])) for h in turned_pairs) == [-1.0, 1.0]
    assert len(model.hypotheses) == 4 + 1 + 2 + 2


def test_every_configuration_of_the_slices_touches_and_fcl_agrees(turned):
    """On each hypothesis's configurations: its contacts hold exactly; FCL finds no penetration, a
    collision just past its first surface, and none a little off all of them (a step of 1e-4 U that
    increases every contact's ``g``, found by an LP on their gradients)."""
    ex, model, lo, hi = turned
    scales, U = ex.discovery.scales, ex.U
    for hyp in model.hypotheses:
        pts = hyp.points[:: max(1, len(hyp.points) // 25)]
        for k in hyp.surfaces:
            assert np.max(np.abs(model.surfaces[k].contact.g_many(pts))) < 1e-12
        assert np.max(ex.oracle.penetration_many(pts)) < 1e-9
        for q in pts:
            # gradients of g in z = q / U (normal_at is the gradient in scaled coordinates)
            # the contacts that hold at q: its own, and others where its set ends on them
            active = [c for c in model.rows if abs(c.g(q)) < 1e-9]  # (the slices' slack is 1e-10 m)
            G = np.stack([model.surfaces[k].contact.normal_at(q) * scales * U for k in hyp.surfaces]
                         + [c.normal_at(q) * scales * U for c in active])
            into = q - 1e-4 * U * G[0] / np.max(np.abs(G[0]))
            assert ex.oracle.colliding_many(into[None], model.surfaces[hyp.surfaces[0]].part)[0]
            res = linprog(np.zeros(3), A_ub=-G / np.linalg.norm(G, axis=1, keepdims=True), b_ub=-np.ones(len(G)),
                          bounds=[(-1e3, 1e3)] * 3, method="highs")
            assert res.status == 0  # the part can leave every contact at once
            off = q + 1e-4 * U * res.x / np.max(np.abs(res.x))
            assert not ex.oracle.colliding_many(off[None])[0]


def test_a_peg_turned_over_the_hole_is_not_inside_the_rim():
    """tasks/peg_hole_3dof.yaml with discovery round the start only: discovery finds the peg's lower-left
    corner on the rim's top face but never its lower-right corner there (over the hole), so an axis's
    separation taken over the contacts found put the corner's set at every turn, 0.35 mm deep in the rim where
    the peg turns the other way. Over every vertex of the other side (the separating axis theorem), every
    configuration of every hypothesis where discovery sampled 2 U round it touches without penetrating, as
    FCL says (farther off, a part discovery never touched, the hole's bottom, is not known)."""
    task = on_demand(load_task(ROOT / "tasks" / "peg_hole_3dof.yaml"))
    task = dataclasses.replace(task, planning=dataclasses.replace(task.planning, surface_step=1.0))
    ex = Exploration(task)
    c = np.asarray(task.start.configuration, dtype=float)
    ws = np.asarray(task.workspace, dtype=float)
    ex.discovery.cover(np.r_[c[:2] - 6 * ex.U[:2], ws[2, 0]], np.r_[c[:2] + 6 * ex.U[:2], ws[2, 1]])
    ex.model.refresh()
    ex.model.finish(ex.discovery.step)
    assert len(ex.model.hypotheses) >= 8
    checked = 0
    for hyp in ex.model.hypotheses:
        pts = hyp.points[np.all(np.abs(hyp.points[:, :2] - c[:2]) <= 4 * ex.U[:2], axis=1)]
        pts = pts[:: max(1, len(pts) // 200)]
        if len(pts):
            assert np.max(ex.oracle.penetration_many(pts)) < 1e-9, hyp.keys
            checked += 1
    assert checked >= 6


def test_a_label_has_a_witness_in_the_box_on_its_surfaces(turned):
    ex, model, lo, hi = turned
    Q = _corner_cells(ex, lo, hi, 60, seed=5)
    lab = model.labels(Q)
    assert lab.any(axis=0).sum() >= 6  # the draws meet most hypotheses
    for q_hat, row in zip(Q, lab):
        for h in np.flatnonzero(row):
            w = model.witness(q_hat, h)
            assert w is not None and np.all(np.abs(w - q_hat) <= ex.U * (1 + 1e-8))
            for k in model.hypotheses[h].surfaces:
                assert abs(model.surfaces[k].contact.g(w)) < 1e-12
            assert np.max(ex.oracle.penetration_many(w[None])) < 1e-9


def test_halving_the_slices_leaves_the_labels_unchanged(turned):
    ex, model, lo, hi = turned
    fine = SliceModel(ex.discovery, model.domain, ex.origin, ex.cell, sub=2 * model.sub)
    fine.refresh()
    assert [h.keys for h in fine.hypotheses] == [h.keys for h in model.hypotheses]
    Q = _corner_cells(ex, lo, hi, 400, seed=6)
    assert np.array_equal(fine.labels(Q), model.labels(Q))


def test_every_cell_has_its_exact_label_on_demand():
    """Each grid cell's on-demand SP label against the label from the C-surfaces in closed form
    (``CLOSED_FORM`` of tests/test_rotation_partition.py; the formations: the flush lines at turn 0, the
    corner q = 0, the two turned corners' curves): every cell, a cell not explored (or of empty label) with none. Cells
    whose closed-form box distance is within 2e-3 of 1 are not judged (the closed form samples the turn)."""
    from test_rotation_partition import CLOSED_FORM, _box_distance, _curve_distance

    part = Exploration(on_demand(load_task(FIXTURE))).partition()  # the SPs and their labels: no CGraph
    cs = part.cs
    U = cs.U
    t_all = np.linspace(*cs.domain[2], 4901)
    tn, tp = t_all[t_all < 0], t_all[t_all > 0]
    curves = {("floor:edge8-face4", "wall:edge0-face2"): np.c_[0 * tn, -0.04 * np.sin(tn), tn],
              ("floor:edge0-face4", "wall:edge5-face2"): np.c_[0.04 * np.sin(tp), 0 * tp, tp]}
    names = [_feature_names_of(cs, h) for h in cs.hypotheses[1:]]
    assert sorted(len(m) for m in names) == [1, 1, 1, 1, 2, 2, 3, 3, 6]  # the fixture's nine sets
    centres = part.centres()
    label = part.label_grid.ravel()
    checked = 0
    for j, members in enumerate(names, start=1):
        parts = {m.split(":")[0] for m in members}
        if len(members) == 1:
            axis, sign, fixed, lower = CLOSED_FORM[members[0]]
            t = t_all[np.sign(t_all) == sign]
            d = _box_distance(centres, U, t, fixed, lower, axis)
        elif tuple(sorted(members)) in curves:
            near = np.flatnonzero(np.all(np.abs(centres[:, :2]) < 3 * U[:2], axis=1))
            d = np.full(len(centres), np.inf)
            d[near] = _curve_distance(centres[near], U, curves[tuple(sorted(members))])
        elif len(parts) == 1:  # a face flush on its part: the line at turn 0
            axis, _, fixed, lower = CLOSED_FORM["floor:face1-face4" if parts == {"floor"} else "wall:face3-face2"]
            d = _box_distance(centres, U, np.array([0.0]), fixed, lower, axis)
        else:  # flush in the corner: q = 0
            d = np.max(np.abs(centres) / U, axis=1)
        clear = np.abs(d - 1.0) > 2e-3
        mine = (label >> j & 1).astype(bool)
        wrong = clear & (mine != (d <= 1.0))
        assert not wrong.any(), (f"{'+'.join(members)}: {wrong.sum()} cells, e.g. q = {centres[wrong][0]} "
                                 f"(closed-form box distance {d[wrong][0]:.3f})")
        checked += clear.sum()
    assert checked > 0.99 * len(centres) * len(names)


def _feature_names_of(cs, h) -> list[str]:
    return [f"{cs.surfaces[i].part_name}:{cs.surfaces[i].contact.moving.kind}{cs.surfaces[i].contact.moving.index}-"
            f"{cs.surfaces[i].contact.env.kind}{cs.surfaces[i].contact.env.index}" for i in h.surfaces]


def test_on_demand_refuses_rotations_it_does_not_handle():
    import yaml

    from pfplan.spec import task_from_dict

    check_supported(on_demand(load_task(FIXTURE)))  # no error
    check_supported(on_demand(load_task(ROOT / "tasks" / "cube_corner_6dof.yaml")))  # six dofs: no error
    doc = yaml.safe_load((ROOT / "tasks" / "cube_corner_6dof.yaml").read_text())
    keep = [0, 1, 3, 5]  # x y rx rz: two translations and two turns
    doc["dofs"] = [doc["dofs"][i] for i in keep]
    for key in ("configuration", "spread"):
        doc["start"][key] = [doc["start"][key][i] for i in keep]
    doc["uncertainty"]["position"] = [doc["uncertainty"]["position"][i] for i in keep]
    doc["workspace"] = {k: v for k, v in doc["workspace"].items() if k in doc["dofs"]}
    with pytest.raises(UnsupportedTaskError, match="two translations and one turn, or all six"):
        check_supported(on_demand(task_from_dict(doc)))


def test_parallel_lines_of_two_axes_are_one_where_they_coincide():
    """A face flush on a face carries two contacts of different axes (the peg's corner on the rim's
    face, the rim's corner on the peg's face) whose lines are the same: one line; parallel and apart:
    no set; crossing: both."""
    from pfplan.on_demand.slice_geometry import distinct_lines

    A = np.array([[0.0, 1.0], [0.0, -2.0], [0.0, 1.0], [1.0, 1.0]])
    B = np.array([0.5, -1.0, 0.7, 0.0])
    assert distinct_lines(A, B, [0, 1]) == [0]  # y = -0.5 both (antiparallel, scaled)
    assert distinct_lines(A, B, [0, 2]) is None  # y = -0.5 and y = -0.7
    assert distinct_lines(A, B, [0, 3]) == [0, 3]


def test_a_box_off_the_lattice_or_past_it_is_labelled_from_slices_of_its_own(turned):
    """At run time a measured turn is anywhere: a box whose ends are not lattice slices gets the two
    end slices; one past the lattice's turns, slices of its own. A box whose turns lie within two
    neighbouring cells' boxes meets nothing they do not; past the lattice, the labels are those of a
    model whose domain reaches further in the turn."""
    ex, model, lo, hi = turned
    Q = _corner_cells(ex, lo, hi, 40, seed=7)
    shifted = Q.copy()
    shifted[:, 2] += 0.37 * model.delta
    wide = model.labels(Q) | model.labels(Q + np.array([0.0, 0.0, model.delta]))
    assert not np.any(model.labels(shifted) & ~wide)  # its turns lie within the two cells' boxes'
    # past the lattice: as a model whose domain reaches further in the turn labels it
    far = model.domain.copy()
    far[2, 1] += 3 * model.U[2]
    wider = SliceModel(ex.discovery, far, ex.origin, ex.cell, sub=model.sub)
    wider.refresh()
    past = _corner_cells(ex, lo, hi, 30, seed=8)
    past[:, 2] = model.lattice[-1] + 0.25 * model.U[2]
    mine, theirs = model.labels(past), wider.labels(past)
    common = [(h, [k.keys for k in wider.hypotheses].index(hyp.keys)) for h, hyp in enumerate(model.hypotheses)
              if hyp.keys in [k.keys for k in wider.hypotheses]]
    assert len(common) >= 6
    for h, k in common:
        assert np.array_equal(mine[:, h], theirs[:, k])


def test_the_slice_geometry_examples_hold():
    """The docstring examples of pfplan/on_demand/slice_geometry.py (one was wrong and unrun before)."""
    import doctest

    from pfplan.on_demand import slice_geometry

    result = doctest.testmod(slice_geometry)
    assert result.attempted > 0 and result.failed == 0
