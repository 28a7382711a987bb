"""CGraph: contiguity rules and SP frontiers."""

from __future__ import annotations

import numpy as np
import pytest


def test_frontier_normals_point_from_one_sp_into_the_other(shipped):
    """Stepping a little along a frontier normal from the frontier enters the other SP."""
    part, fr = shipped.partition, shipped.frontiers
    cs = shipped.cs
    for (p, c), normals in fr.normals.items():
        if not fr.adjacent(p, c):
            continue
        label_c = part.sps[c].label & ~1
        centres = part.centres()[part.sp_grid.ravel() == p]
        hit = False
        for n in normals:
            step = 2.0 * part.cell * n / cs.scales / np.linalg.norm(n / cs.scales)
            labels = cs.labels(centres + step, free_mask=np.zeros(len(centres), bool)) & ~1
            hit |= bool(np.any(labels == label_c))
        assert hit, (part.sps[p].name, part.sps[c].name)


def test_contiguity_rules(shipped):
    """Null-null across SPs, null-force within an SP, never null-force across SPs."""
    part, g = shipped.partition, shipped.cgraph
    by = {s.name: s for s in part.states}
    for a, b in g.edges():
        s, t = by[a], by[b]
        if s.sp != t.sp:
            assert s.null_force == t.null_force
            assert shipped.frontiers.adjacent(s.sp, t.sp)
            if not s.null_force:
                assert set(s.directions.tolist()) & set(t.directions.tolist())
    for sp in part.sps:
        null = part.states[part.null_of[sp.index]]
        for s in part.states:
            if s.sp == sp.index and not s.null_force:
                assert g.has_edge(null.name, s.name)


@pytest.mark.parametrize("task", ["tasks/block_corner_3d.yaml", "tests/data/rotation/block_corner_rz.yaml"])
def test_frontier_bisection_is_the_label_bisection(task):
    """``_bisect_label`` skips hypotheses that cannot change along a segment, and decides a step from
    a distance asked earlier or the sample found nearest then; it must land where bisecting on the
    full label does, on every face between two SPs of a 3-dof task, translational or turning."""
    from conftest import ROOT, analysis
    from pfplan.cgraph import _bisect_label

    an = analysis(str(ROOT / task))
    part, cs = an.partition, an.cs
    grid = part.sp_grid
    a_idx, b_idx = [], []
    for ax in range(grid.ndim):
        e = np.eye(grid.ndim, dtype=int)[ax]
        idx = np.argwhere(np.ones(grid.shape, bool))
        idx = idx[idx[:, ax] < grid.shape[ax] - 1]
        lo, hi = grid[tuple(idx.T)], grid[tuple((idx + e).T)]
        keep = (lo != hi) & (lo >= 0) & (hi >= 0)
        a_idx.append(idx[keep])
        b_idx.append(idx[keep] + e)
    a = part.origin + np.concatenate(a_idx) * part.cell
    b = part.origin + np.concatenate(b_idx) * part.cell
    label_a = part.label_grid[tuple(np.concatenate(a_idx).T)]
    assert len(a) > 50
    lo, hi = np.zeros(len(a)), np.ones(len(a))
    for _ in range(20):
        t = 0.5 * (lo + hi)
        x = a + t[:, None] * (b - a)
        same = (cs.labels(x, free_mask=np.zeros(len(x), bool)) & ~np.int64(1)) == (label_a & ~np.int64(1))
        lo, hi = np.where(same, t, lo), np.where(same, hi, t)
    expected = a + (0.5 * (lo + hi))[:, None] * (b - a)
    assert np.array_equal(_bisect_label(part, a, b, label_a), expected)


def test_a_one_cell_sp_is_contiguous_with_each_sp_it_shares_a_face_with():
    """An SP of one grid cell shares one face with each neighbour; at ``MIN_FACES`` faces it had no neighbour
    at all, an island whose states led only to each other (peg-rz-002 and peg-ry-000 of the seed-1 rotating
    family were refused so). SPs of more cells still need ``MIN_FACES`` faces (a corner meeting is no frontier)."""
    from pfplan.cgraph import MIN_FACES, Frontiers, small_sps

    assert MIN_FACES == 2
    grid = np.zeros((4, 4, 4), int)
    grid[2:] = 1
    grid[1, 1, 1] = 2  # one cell inside SP 0
    grid[3, 3, 3] = 3  # one cell in a corner of SP 1
    grid[0, 0, 0] = -1  # no SP
    assert small_sps(grid) == {2: 1, 3: 1}
    fr = Frontiers(faces={(0, 2): 1, (1, 3): 1, (0, 1): 1, (0, 3): 3}, normals={}, small=small_sps(grid))
    assert fr.adjacent(0, 2) and fr.adjacent(2, 0) and fr.adjacent(1, 3) and fr.adjacent(0, 3)
    assert not fr.adjacent(0, 1)  # two SPs of many cells meeting at one face
    assert not fr.adjacent(2, 3)  # no face at all
    assert not Frontiers(faces={(0, 1): 1}, normals={}).adjacent(0, 1)  # no small SP given: MIN_FACES


def test_no_sp_is_an_island_when_it_shares_faces_with_others(shipped):
    """Every SP that shares a cell face with another SP is contiguous with at least one of them."""
    fr, part = shipped.frontiers, shipped.partition
    sharing = {p for key in fr.faces for p in key}
    adjacent = {p for (p, c) in fr.faces if fr.adjacent(p, c)} | {c for (p, c) in fr.faces if fr.adjacent(p, c)}
    assert sharing <= adjacent, sorted(part.sps[p].name for p in sharing - adjacent)
