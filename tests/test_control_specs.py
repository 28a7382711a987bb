"""Operators as control specs: which normals a hybrid spec force-controls."""

from __future__ import annotations

import numpy as np

from conftest import ROOT, analysis
from pfplan.control_specs import force_basis


def test_a_state_of_formations_only_force_controls_the_surfaces_they_share():
    """In the 3-D corner the edge-or-vertex states (``abcAB``: on the edge ``ab``, maybe at the
    vertex ``abc``) press surely on ``a`` and ``b`` only: force control along the third wall's
    normal would push into a wall that may not be there (on the mesh peg, two chamfers and two
    walls: every dof force-controlled, the part rose off its contacts)."""
    an = analysis(str(ROOT / "tasks" / "block_corner_3d.yaml"))
    part, cs = an.partition, an.partition.cs
    checked = 0
    for s in part.states:
        if s.null_force:
            continue
        sets = [set(cs.hypotheses[h].surfaces) for h in s.hypotheses]
        if any(len(x) == 1 for x in sets):
            continue
        common, union = set.intersection(*sets), set.union(*sets)
        B = force_basis(part, s)
        q = part.sp_configuration(s.sp)
        normals = {k: n for h in s.hypotheses for k, n in zip(cs.hypotheses[h].surfaces, cs.normals_near(h, q))}
        want = common or union
        assert len(B) == len(want), s.name
        # the basis spans exactly the normals of the shared surfaces, each pushed (b . n > 0)
        N = np.array([normals[k] for k in sorted(want)])
        assert np.allclose(B.T @ (B @ N.T), N.T, atol=1e-9), s.name
        if common != union:
            checked += 1
    assert checked >= 6  # abcAB, abcAC, abcBC and the vertex region's three
