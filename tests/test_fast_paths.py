"""The six-dof planner's geometric fast paths against the slow paths they replaced (issue 9, plan time).

* a contact's normal with the chain computed once per configuration (``chain_at``) against ``normal_at``;
* the operators' memo of made contacts;
* the slices' labels by the piece index, and slice by slice in groups, against the former loop over the slices.

The numeric kernels' fast paths (NNLS, cones, norms, Jacobians, the friction cone and damper):
tests/test_fast_numerics.py. The rotation slices' arithmetic without numpy's small-array overhead
(pieces.py, minkowski.py, rotation_slices.py) was checked bit for bit against copies of the former code on
branch ``peg6p`` and by the peg's plan file (``cmp``, BENCHMARKS.md); the copies are not kept, and
tests/test_rotation_slices.py tests the slices' geometry itself.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import same
import pfplan.on_demand.rotation_slices as rotation_slices
from pfplan.kinematics import chain_at
from pfplan.on_demand import pieces
from pfplan.on_demand.rotation_slices import RotationSlices



rotations = st.tuples(*[st.floats(-0.06, 0.06, allow_nan=False)] * 3)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.tuples(*[st.floats(-3.0, 3.0, allow_nan=False)] * 6))
def test_a_normal_with_the_chain_once_is_normal_at(peg_6dof_cells, offset):
    task, scene, origin, cell = peg_6dof_cells
    slices = RotationSlices(task, scene.polytopes, origin, cell, sub=2)
    slices.slice((3, 3, 3))
    q = np.asarray(task.start.configuration, dtype=float) + np.asarray(offset) * np.asarray(task.uncertainty.position)
    chain = chain_at(task.dofs, q)
    with np.errstate(all="ignore"):  # an edge-edge contact of edges parallel at q has no normal: nan both ways
        for contact in slices.contacts.values():
            assert same(contact.normal_at(q, chain), contact.normal_at(q))


@pytest.mark.slow  # the transitions of the reduced cube found afresh
def test_the_operators_memo_of_made_contacts_changes_no_transition(monkeypatch, reduced_cube_plan):
    """The transition model of the reduced cube (tests/conftest.py's) with the contacts a damper
    motion makes found once per (SP, h, h2) equals the model found afresh for every pair of states."""
    import pfplan.operators as operators

    an = reduced_cube_plan[0]
    real = operators._rule
    # a fresh memo for every pair of states (``made``, the argument before ``surfaces``)
    monkeypatch.setattr(operators, "_rule", lambda *a: real(*a[:-2], {}, a[-1]))
    fresh = operators.build_transitions(an.partition, an.cgraph, an.frontiers,
                                        boundary=six_dof_exits(an.partition))
    monkeypatch.undo()
    assert list(fresh.successors) == list(an.model.successors)
    for s, succ in an.model.successors.items():
        assert list(succ) == list(fresh.successors[s])
        assert all(same(m, fresh.successors[s][c]) for c, m in succ.items())
        assert same(an.model.jam[s], fresh.jam[s]) and same(an.model.exit[s], fresh.exit[s])


def six_dof_exits(part):
    from pfplan.on_demand.six_dof import exit_normals

    return exit_normals(part, part.cs.oracle)


def _labels_slice_by_slice(slices: RotationSlices, Q: np.ndarray) -> np.ndarray:
    """:meth:`RotationSlices.labels` as it was before the piece index: a Python loop over the boxes' slices,
    each slice's pieces against all the boxes in it."""
    ks, rows = slices.slices_of(Q)
    uniq, inv = np.unique(ks, axis=0, return_inverse=True)
    out = np.zeros((len(Q), len(slices.keys)), dtype=bool)
    Ut, T = slices.U[slices.t], Q[:, slices.t]
    for s, k in enumerate(uniq):
        sl = slices.slice(tuple(k))
        cells = rows[np.ravel(inv) == s]
        if not len(sl.hyp) or not len(cells):
            continue
        Tc = T[cells]
        near = np.all((Tc[:, None] + Ut >= sl.box_lo[None] - pieces.TOL)
                      & (Tc[:, None] - Ut <= sl.box_hi[None] + pieces.TOL), axis=2)
        ii, jj = np.nonzero(near)
        hit = pieces.boxes_meet(Tc[ii], Ut, sl.axes[jj], sl.lo[jj], sl.hi[jj])
        out[cells[ii[hit]], sl.hyp[jj[hit]]] = True
    return out


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.integers(0, 2**31 - 1), st.sampled_from([1, 7, 40]), st.sampled_from([None, 1, 7]),
       st.sampled_from(["index", "slice by slice"]))
def test_the_labels_by_the_piece_index_or_slice_by_slice_are_the_slice_loops_labels(peg_6dof_cells, monkeypatch, seed, count,
                                                                                   at_once, path):
    """Boxes about the start (some past the lattice built so far, so slices are built during the call), one
    and many at a time, by either of the two ways :meth:`RotationSlices.labels` takes (forced), in one group
    or many (small ``PAIRS_AT_ONCE`` / ``CELLS_AT_ONCE``); the slices built by one call are kept for the next
    (the piece index grows)."""
    task, scene, origin, cell = peg_6dof_cells
    monkeypatch.setattr(rotation_slices, "BOXES_PER_SLICE", 10**9 if path == "index" else 0)
    if at_once is not None:
        monkeypatch.setattr(rotation_slices, "PAIRS_AT_ONCE", at_once)
        monkeypatch.setattr(rotation_slices, "CELLS_AT_ONCE", at_once)
    slices = RotationSlices(task, scene.polytopes, origin, cell)
    rng = np.random.default_rng(seed)
    U = np.asarray(task.uncertainty.position, dtype=float)
    start = np.asarray(task.start.configuration, dtype=float)
    met = 0
    for spread in (1.0, 3.0):
        Q = start + rng.uniform(-spread, spread, size=(count, 6)) * U
        Q[:, 2] -= rng.uniform(0.0, 4.0, size=count) * U[2]  # down onto the rim and into the chamfer
        got = slices.labels(Q)
        assert got.shape == (count, len(slices.keys))
        assert np.array_equal(got, _labels_slice_by_slice(slices, Q))
        met += int(got.sum())
    monkeypatch.undo()
    assert met > 0 or count == 1  # the draws of several boxes meet contacts (one box may meet none)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from([1e-3, 2.5e-4]), st.booleans())
def test_the_piece_index_lists_every_piece_a_box_is_near(seed, u, on_borders):
    """Random bounding boxes of pieces in two slices (some on the grid's cell borders, some flat, some wide)
    and boxes (some outside the bound): every (box, piece of its slice) pair that passes the box test's
    prefilter is among the index's candidates."""
    from types import SimpleNamespace

    from pfplan.on_demand.piece_index import PieceIndex

    rng = np.random.default_rng(seed)
    U = np.full(3, u)
    bound = np.array([[-0.01, 0.01], [-0.01, 0.01], [-0.02, 0.005]])
    index = PieceIndex(U, bound)
    slices = []
    for k in range(2):
        m = 40
        a = rng.uniform(bound[:, 0], bound[:, 1], size=(m, 3))
        if on_borders:  # on cell borders, to the last bit
            a = index.origin + np.round((a - index.origin) / index.size) * index.size
        width = rng.choice([0.0, u / 3, 4 * u, 0.02], size=(m, 3))
        b = np.minimum(a + width, bound[:, 1])
        sl = SimpleNamespace(box_lo=a, box_hi=b, axes=np.zeros((m, 2, 3)), lo=np.zeros((m, 2)), hi=np.zeros((m, 2)),
                             hyp=np.arange(m))
        slices.append(((k, 0, 0), sl))
    index.extend(slices[:1])
    index.extend(slices[1:])  # a second extension: the keys stay sorted
    assert np.all(np.diff(index._keys) >= 0)
    T = rng.uniform(bound[:, 0] - 3 * u, bound[:, 1] + 3 * u, size=(30, 3))
    if on_borders:
        T[:10] = index.origin + np.round((T[:10] - index.origin) / index.size) * index.size + U
    serials = np.repeat([0, 1], len(T))
    rows = np.tile(np.arange(len(T)), 2)
    row, piece = index.pairs(serials, rows, T, U)
    got = set(zip(row.tolist(), piece.tolist()))
    lo, hi = index.rows("box_lo"), index.rows("box_hi")
    for s, (start, (_, sl)) in enumerate(zip((0, 40), slices)):
        for i, t in enumerate(T):
            near = np.all((t + U >= lo[start:start + 40] - pieces.TOL) & (t - U <= hi[start:start + 40] + pieces.TOL),
                          axis=1)
            for j in np.flatnonzero(near):
                assert (i, start + j) in got
