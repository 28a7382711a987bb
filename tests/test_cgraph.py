"""CGraph: contiguity rules and SP frontiers."""

from __future__ import annotations

import numpy as np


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
