"""Operators as control specs: which normals a hybrid spec force-controls."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from conftest import ROOT, analysis
from pfplan.bases import orthonormal_basis
from pfplan.control_specs import force_basis, yielding_hybrid_spec
from pfplan.plan_model import AccommodatingHybridSpec, HybridSpec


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


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2), st.lists(st.floats(-1, 1), min_size=9, max_size=9),
       st.lists(st.floats(-1, 1), min_size=3, max_size=3), st.lists(st.integers(0, 2), max_size=2, unique=True))
def test_a_yielding_hybrid_spec_moves_along_the_directions_part_off_its_basis_not_rescaled(k, raw, d, held):
    """The run-time hybrid spec of a turning task (:func:`pfplan.control_specs.yielding_hybrid_spec`): the
    plan's basis and force, the velocity the direction has off the basis (the plan's spec rescales it to
    the full speed: a direction mostly along the basis then turned at most of the speed), yielding by the
    damping law's admittance, the held dofs passed on."""
    d = np.asarray(d, float)
    assume(np.linalg.norm(d) > 0.1)
    d = d / np.linalg.norm(d)
    rows = np.asarray(raw, float).reshape(3, 3)[:k]
    assume(k == 0 or np.linalg.matrix_rank(rows, tol=1e-3) == k)
    B = orthonormal_basis(list(rows), 3)
    planned = HybridSpec(tuple(tuple(map(float, b)) for b in B), 2.0, (1.0, 0.0, 0.0), 0.03)
    spec = yielding_hybrid_spec(planned, d, 0.006, tuple(held))
    assert isinstance(spec, AccommodatingHybridSpec)
    assert spec.force_basis == planned.force_basis and spec.force == 2.0 and spec.speed == 0.03
    assert spec.admittance == 0.006 and spec.held == tuple(held)
    v = np.asarray(spec.velocity_direction)
    free = d - (B.T @ (B @ d) if len(B) else 0.0)
    if np.linalg.norm(free) < 1e-6:
        assert np.allclose(v, d)  # along the basis alone: force control only (the controller projects it away)
    else:
        assert np.allclose(v, free, atol=1e-12)
        assert np.linalg.norm(v) <= 1.0 + 1e-9
        assert len(B) == 0 or np.allclose(B @ v, 0.0, atol=1e-9)


def test_a_push_along_the_normals_with_a_small_turn_turns_at_the_directions_own_rate():
    """The case behind the rule (peg-rz-006 of the seed-1 rotating family, ``cdjmCD``): the direction
    (0.00, 0.99, 0.12) pressed on the rim (normal (0.03, 0.94, -0.33)) and a wall (1, -0.03, 0); the plan's spec
    turned at 0.94 of the speed along the one free direction, the run-time spec at the direction's own 0.42."""
    B = orthonormal_basis([np.array([0.0273, 0.9436, -0.3299]), np.array([0.9996, -0.0289, 0.0])], 3)
    d = np.array([0.001, 0.993, 0.118]) / np.linalg.norm([0.001, 0.993, 0.118])
    free = d - B.T @ (B @ d)
    planned = HybridSpec(tuple(tuple(b) for b in B), 2.0, tuple(free / np.linalg.norm(free)), 0.03)
    spec = yielding_hybrid_spec(planned, d, 0.006)
    assert abs(planned.velocity_direction[2]) > 0.9
    assert 0.3 < abs(spec.velocity_direction[2]) < 0.5
