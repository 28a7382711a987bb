"""The planner's numeric fast paths against the slow paths they replaced, bit for bit (issue 9, plan time).

* ``cross_rows`` against ``np.cross``;
* ``extreme_rays`` (certificates, then NNLS where none applies) against ``extreme_rays_by_nnls`` (one NNLS
  per row), on cones like those of the six-dof partition (clusters of normals rounded to 3 decimals) and
  on cones built to hold rows within and just outside the tolerance;
* the friction cone's certificates against its NNLS;
* ``cones.nnls`` against scipy's, ``near_cone`` against the NNLS, ``arrays.norm`` against numpy's, the
  point Jacobian against the one filled column by column, the widened damper's certificate against the
  damper without it.

The geometric fast paths (a contact's normal with the chain once, the operators' memo, the slices' labels by
the piece index): tests/test_fast_paths.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import same
import pfplan.on_demand.cone_rays as cone_rays
from pfplan.on_demand import pieces
from pfplan.on_demand.cone_rays import extreme_rays, extreme_rays_by_nnls


coords = st.floats(-2.0, 2.0, allow_nan=False, width=64)
vec3 = st.tuples(coords, coords, coords).map(lambda t: np.array(t, dtype=float))


@settings(max_examples=200, deadline=None)
@given(st.lists(vec3, min_size=1, max_size=6), st.lists(vec3, min_size=1, max_size=6))
def test_cross_rows_is_nps_cross_bit_for_bit(a, b):
    A, B = np.stack(a), np.stack(b)
    assert same(pieces.cross_rows(A[0], B[0]), np.cross(A[0], B[0]))
    assert same(pieces.cross_rows(A[:, None, :], B[None]), np.cross(A[:, None, :], B[None]))
    from pfplan.kinematics import cross3  # the contacts' edge-edge normals (features.BasicContact._frame)

    assert same(np.array(cross3(A[0], B[-1])) * -1.0, np.cross(A[0], B[-1]) * -1.0)


def _cone_rows(seed: int, clusters: int, per: int, spread: float, inside: int, outside: float) -> np.ndarray:
    """Rows like those of :meth:`SixDofContactSpace.normals_over`: ``clusters`` directions within 60 degrees
    of one axis, each with ``per`` perturbed copies, rounded to 3 decimals, unit, unique; then ``inside``
    non-negative combinations of them (within the cone) and as many rows ``outside`` (in angle) past one
    of them, away from the cone's axis (these two unrounded)."""
    rng = np.random.default_rng(seed)
    axis = np.eye(6)[2]
    base = axis + rng.uniform(-0.8, 0.8, size=(clusters, 6)) * (1 - axis)
    rows = np.repeat(base, per, axis=0) + rng.normal(scale=spread, size=(clusters * per, 6))
    rows /= np.linalg.norm(rows, axis=1, keepdims=True)
    rows = np.round(rows, 3)
    rows /= np.linalg.norm(rows, axis=1, keepdims=True)
    combos = rng.dirichlet(np.ones(len(rows)) * 0.3, size=inside) @ rows
    past = rows[rng.integers(0, len(rows), inside)]
    past = past + outside * (past - axis)  # not rounded: some within the tolerance of the cone, some just past
    G = np.vstack([rows, combos, past])
    G /= np.linalg.norm(G, axis=1, keepdims=True)
    return np.unique(G, axis=0)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 6), st.integers(2, 40), st.sampled_from([1e-3, 1e-2, 5e-2]),
       st.integers(0, 20), st.sampled_from([1e-7, 1e-6, 2e-6, 1e-4]))
def test_extreme_rays_equal_one_nnls_per_row(seed, clusters, per, spread, inside, outside):
    G = _cone_rows(seed, clusters, per, spread, inside, outside)
    assert same(extreme_rays(G), extreme_rays_by_nnls(G))


def test_extreme_rays_decide_most_rows_by_certificates(monkeypatch):
    """On a cone of 600 rows like the partition's, the fast path asks the slow test for few rows, and
    still gives its answer."""
    G = _cone_rows(3, 6, 100, 1e-2, 0, 0.0)
    asked = []
    real = cone_rays.project_cone

    def counting(v, generators):
        asked.append(len(generators))
        return real(v, generators)

    monkeypatch.setattr(cone_rays, "project_cone", counting)
    got = extreme_rays(G)
    full = sum(1 for n in asked if n >= len(got) - 1 and n > 200)  # projections on (nearly) all the rows
    monkeypatch.undo()
    assert same(got, extreme_rays_by_nnls(G))
    assert len(G) > 300 and full < 0.1 * len(G)


def _contacts(seed: int, count: int, spread: float) -> np.ndarray:
    """``count`` unit generalized normals in six dofs about a few directions (like a part's contacts on
    several walls: ``spread`` 1 puts some on opposite sides, a cone with no bound on its coefficients)."""
    rng = np.random.default_rng(seed)
    axis = np.eye(6)[2]
    N = axis + spread * rng.uniform(-1.0, 1.0, size=(count, 6))
    return N / np.linalg.norm(N, axis=1, keepdims=True)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(3, 30), st.sampled_from([0.2, 0.6, 1.5]),
       st.sampled_from([0.1, 0.3, 0.6]), st.integers(0, 2**31 - 1))
def test_the_friction_cone_certificates_give_the_nnls_answer(seed, count, spread, mu, force_seed):
    """``in_friction_cone`` on cones of more rays than the certificates' threshold equals one NNLS over all
    the rays, for forces inside, outside and near the cone's boundary (a ray plus a small push out)."""
    import pfplan.friction as friction

    normals = _contacts(seed, count, spread)
    rays, _ = friction._cached_cone(np.ascontiguousarray(normals).tobytes(), 6, mu, None)
    assert len(rays) > friction._FEW_RAYS
    rng = np.random.default_rng(force_seed)
    forces = [rng.normal(size=6), rng.dirichlet(np.ones(len(rays))) @ rays]
    forces += [rays[rng.integers(len(rays))] + eps * rng.normal(size=6) for eps in (1e-9, 1e-7, 1e-5, 1e-2)]
    for f in forces:
        unit = f / np.linalg.norm(f)
        _, res = friction.nnls(rays.T, unit)
        assert friction.in_friction_cone(f, normals, mu) == (res <= friction.CONE_TOL)


def test_the_friction_cone_certificates_decide_most_forces(monkeypatch):
    """The fast path answers most forces without the NNLS over every ray (else it would be no faster)."""
    import pfplan.friction as friction

    normals = _contacts(5, 24, 0.6)
    rng = np.random.default_rng(1)
    decided = []
    real = friction._cone_certificate
    monkeypatch.setattr(friction, "_cone_certificate", lambda *a: decided.append(real(*a)) or decided[-1])
    for _ in range(200):
        friction.in_friction_cone(rng.normal(size=6), normals, 0.3)
    assert len(decided) == 200 and sum(v is not None for v in decided) >= 150


def test_the_cone_rays_examples_hold():
    import doctest

    result = doctest.testmod(cone_rays)
    assert result.attempted >= 2 and result.failed == 0


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 7), st.integers(1, 60), st.sampled_from(["normal", "cone", "ties"]))
def test_the_fast_nnls_is_scipys_bit_for_bit(seed, m, n, kind):
    """``cones.nnls`` (the compiled routine without scipy's per-call checks) gives scipy's ``nnls`` solution
    and residual bit for bit: random systems, cones of unit rays about an axis (as the cones and friction
    dampers ask, ``A`` a transposed view), and rays repeated or zero (ties in the active set)."""
    from scipy.optimize import nnls as scipy_nnls

    from pfplan.cones import nnls

    rng = np.random.default_rng(seed)
    G = rng.normal(size=(n, m))
    if kind == "cone":
        G = np.eye(m)[0] + 0.5 * G
        G /= np.linalg.norm(G, axis=1, keepdims=True)
    elif kind == "ties":
        G = np.round(G, 1)
        G[rng.integers(n)] = 0.0
        G = np.vstack([G, G[: n // 2]])
    b = rng.normal(size=m)
    x, r = nnls(G.T, b)
    x0, r0 = scipy_nnls(G.T, b)
    assert same(x, x0) and same(np.float64(r), np.float64(r0))


# the third case sums inf and -inf in pfplan.cones.nnls's finiteness check: numpy warns, and the NaN sends it to scipy
@pytest.mark.filterwarnings("ignore:invalid value encountered in reduce:RuntimeWarning")
def test_the_fast_nnls_leaves_non_finite_input_to_scipy():
    """A NaN or an infinity in ``A`` or ``b`` raises scipy's ValueError (the fast path takes finite input only)."""
    from pfplan.cones import nnls

    A, b = np.eye(3), np.ones(3)
    for bad_A, bad_b in ((A * np.nan, b), (A, b * np.inf), (np.where(A > 0, np.inf, -np.inf), b)):
        with pytest.raises(ValueError):
            nnls(bad_A, bad_b)


def _cone_about(rng, count: int, spread: float, n: int = 6) -> np.ndarray:
    """``count`` unit rays about a random axis (``spread`` 1 and more: cones that are not pointed)."""
    axis = rng.normal(size=n)
    G = axis / np.linalg.norm(axis) + spread * rng.uniform(-1.0, 1.0, size=(count, n))
    return G / np.linalg.norm(G, axis=1, keepdims=True)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(7, 60), st.sampled_from([0.05, 0.2, 0.5, 1.5]),
       st.sampled_from([(0.29, 0.17), (0.0, 0.05), (0.6, 0.4), (1.0, 0.6)]))
def test_near_cone_gives_the_nnls_answer(seed, count, spread, angles):
    """``near_cone`` (certificates, then NNLS) equals ``angle_to_cone``'s NNLS angle thresholded, for (nearly) unit
    directions spread over the sphere and directions placed just inside and just outside the widened
    cone (a generator turned by ``alpha`` plus or minus a hair), on pointed and unpointed cones."""
    from pfplan.cones import angle_to_cone, near_cone, project_cone

    mu_angle, u_phi = angles
    rng = np.random.default_rng(seed)
    G = _cone_about(rng, count, spread)
    D = rng.normal(size=(300, 6))
    alpha = mu_angle + u_phi
    for e in rng.normal(size=(80, 6)):  # at angle alpha +- a hair from the cone: off its nearest point p
        p = project_cone(e, G)  # along the residual e - p (the nearest point of p + s (e - p) stays p)
        r = e - p
        if np.linalg.norm(p) < 1e-6 or np.linalg.norm(r) < 1e-6:
            continue
        a = alpha + rng.choice([-1e-5, -3e-7, 3e-7, 1e-5])
        D = np.vstack([D, np.cos(a) * p / np.linalg.norm(p) + np.sin(a) * r / np.linalg.norm(r)])
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    D *= 1.0 + 2e-12 * rng.uniform(-1.0, 1.0, size=(len(D), 1))  # unit as the candidate directions are
    expected = np.maximum(0.0, angle_to_cone(D, G) - mu_angle) <= u_phi
    assert np.array_equal(near_cone(D, G, mu_angle, u_phi), expected)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 160), st.sampled_from([0.05, 0.2, 0.5, 1.5]),
       st.sampled_from([(0.29, 0.17), (0.0, 0.05), (0.6, 0.4), (1.0, 0.6)]))
def test_near_cone_one_gives_the_nnls_answer(seed, count, spread, angles):
    """``near_cone_one`` (one direction: its two certificates, then NNLS) equals ``angle_to_cone``'s NNLS angle
    thresholded, for directions spread over the sphere, at ``alpha`` plus or minus a hair from a generator (the
    inside certificate's edge) and just either side of the plane where the cone's nearest generator is orthogonal
    (the outside one's), unit as a reading divided by its norm is."""
    from pfplan.cones import angle_to_cone, cone_shape, near_cone_one

    mu_angle, u_phi = angles
    rng = np.random.default_rng(seed)
    G = _cone_about(rng, count, spread)
    alpha = mu_angle + u_phi
    D = list(rng.normal(size=(200, 6)))
    for g in G[rng.integers(0, len(G), 40)]:  # at alpha +- a hair from a generator
        w = rng.normal(size=6)
        w -= (w @ g) * g
        a = alpha + rng.choice([-1e-5, -3e-7, 3e-7, 1e-5])
        D.append(np.cos(a) * g + np.sin(a) * w / np.linalg.norm(w))
    for e in rng.normal(size=(40, 6)):  # the largest d . g_j just below or above zero
        best = int(np.argmax(G @ e))
        D.append(e - ((G[best] @ e) + rng.choice([-1e-9, -1e-13, 1e-13, 1e-9])) * G[best])
    for d in D:
        d = d / np.linalg.norm(d)  # as the run-time path divides a reading by its norm
        expected = max(0.0, float(angle_to_cone(d[None], G)[0]) - mu_angle) <= u_phi
        assert near_cone_one(d, G, mu_angle, u_phi, cone_shape(G)) == expected
        assert near_cone_one(d, G, mu_angle, u_phi, (False, None, 0.0)) == expected  # the NNLS alone


def test_near_cone_one_decides_directions_without_the_nnls(monkeypatch):
    """Its certificates decide a direction near a generator and one facing away from the cone with no NNLS."""
    import pfplan.cones as cones

    rng = np.random.default_rng(5)
    G = _cone_about(rng, 40, 0.3)
    calls = []
    real = cones.project_cone
    monkeypatch.setattr(cones, "project_cone", lambda v, g: calls.append(1) or real(v, g))
    axis = G.sum(axis=0) / np.linalg.norm(G.sum(axis=0))
    shape = cones.cone_shape(G)
    assert shape[1] is not None  # pointed
    assert cones.near_cone_one(G[0], G, 0.29, 0.17, shape)
    assert not cones.near_cone_one(-axis, G, 0.29, 0.17, shape)
    w = rng.normal(size=6)
    w -= (w @ axis) * axis
    side = np.cos(1.2) * axis + np.sin(1.2) * w / np.linalg.norm(w)  # 1.2 rad off the axis: past the bound, d . g > 0
    assert (G @ side).max() > 0 and not cones.near_cone_one(side, G, 0.29, 0.17, shape)
    assert not calls


def test_near_cone_decides_most_directions_without_the_nnls(monkeypatch):
    """On a pointed cone like the six-dof partition's the certificates leave most directions unprojected
    (else near_cone would be no faster than angle_to_cone)."""
    import pfplan.cones as cones

    rng = np.random.default_rng(3)
    G = _cone_about(rng, 40, 0.3)
    D = rng.normal(size=(400, 6))
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    calls = []
    real = cones.project_cone
    monkeypatch.setattr(cones, "project_cone", lambda v, g: calls.append(1) or real(v, g))
    cones.near_cone(D, G, 0.29, 0.17)
    assert 0 < len(calls) <= 100


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from([3, 6, 48]), st.sampled_from([1e-300, 1e-8, 1.0, 1e150]))
def test_arrays_norm_is_numpys_norm_bit_for_bit(seed, size, scale):
    """``arrays.norm`` (now also the contact normals', the dampers' and the cones' norm, always of a new
    contiguous vector) equals ``float(np.linalg.norm(v))`` bit for bit: tiny and huge entries (underflow,
    overflow), and the vectors those callers pass (a product, a difference)."""
    from pfplan.arrays import norm

    rng = np.random.default_rng(seed)
    v = scale * rng.normal(size=size)
    M = rng.normal(size=(size, 4))
    for x in (v, M @ rng.normal(size=4), v - M[:, 0]):
        assert same(np.float64(norm(x)), np.float64(np.linalg.norm(x)))


def _point_jacobian_filled(dofs, q, p_W):
    """The former ``point_jacobian``: np.zeros filled column by column (the reference)."""
    from pfplan.kinematics import _EYE, _turn_axes, cross3, full_configuration
    from pfplan.dofs import world_axis

    c = full_configuration(dofs, q)
    origin, axes = c[:3], _turn_axes(c)
    lever = np.asarray(p_W, dtype=float) - origin
    J = np.zeros((3, len(dofs)))
    for i, d in enumerate(dofs):
        J[:, i] = cross3(axes[d], lever) if d in axes else _EYE[world_axis(d)]
    return J


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from([("x", "y", "z", "rx", "ry", "rz"), ("x", "y", "rz"), ("x", "y"),
                                                   ("z", "rx", "ry"), ("rz", "x")]))
def test_point_jacobian_is_the_filled_one_bit_for_bit(seed, dofs):
    """``point_jacobian`` (columns stacked at once) equals the former column-by-column fill bit for bit, in
    values and in memory layout (C order: ``J.T @ n`` then makes the same BLAS call), with and without the
    chain, and so does a contact's generalized normal built on it."""
    from pfplan.kinematics import chain_at, point_jacobian

    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.0, 1.0, size=len(dofs))
    p = rng.normal(size=3) * rng.choice([1e-3, 1.0])
    want = _point_jacobian_filled(dofs, q, p)
    for got in (point_jacobian(dofs, q, p), point_jacobian(dofs, q, p, chain_at(dofs, q))):
        assert same(got, want) and got.flags["C_CONTIGUOUS"]
        n = rng.normal(size=3)
        assert same(got.T @ n, want.T @ n)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 24), st.sampled_from([0.2, 0.6, 1.5]),
       st.sampled_from([0.1, 0.3, 0.6]))
def test_the_widened_damper_with_its_beyond_the_cone_certificate_is_the_damper_without(seed, count, spread, mu):
    """``friction_damper`` with ``_beyond_friction_cone`` (sliding decided from the frictionless motion's
    distance to the normals' cone, no NNLS on the friction cone's rays) gives the same motion, reaction and
    contacts, bit for bit, as with every such direction asked of ``in_friction_cone``: random commands, unit
    and not, and commands whose reaction lies just inside or outside the friction cone (a ray, pushed)."""
    import pfplan.friction as friction

    normals = _contacts(seed, count, spread)
    rays, _ = friction._cached_cone(np.ascontiguousarray(normals).tobytes(), 6, mu, None)
    rng = np.random.default_rng(seed + 1)
    D = list(rng.normal(size=(60, 6)))
    D += [-(rays[rng.integers(len(rays))] + eps * rng.normal(size=6)) for eps in (1e-9, 1e-7, 1e-5, 1e-3, 0.1, 0.3)
          for _ in range(4)]
    D = [d / np.linalg.norm(d) * scale for d in D for scale in (1.0, rng.uniform(0.2, 5.0))]
    fast = [friction.friction_damper(d, normals, mu) for d in D]
    fired = []
    real = friction._beyond_friction_cone
    try:
        friction._beyond_friction_cone = lambda *a: fired.append(real(*a)) and False
        slow = [friction.friction_damper(d, normals, mu) for d in D]
    finally:
        friction._beyond_friction_cone = real
    for (v, f, act), (v0, f0, act0) in zip(fast, slow):
        assert same(v, v0) and same(f, f0) and act == act0


def test_the_beyond_the_cone_certificate_decides_some_slides():
    """On contacts like a peg's (the six-dof partition's hypotheses hold 2 to 40) the certificate takes a
    part of the sliding commands off the friction cone's NNLS (else it would only cost time)."""
    import pfplan.friction as friction

    normals = _contacts(5, 8, 0.3)
    rng = np.random.default_rng(2)
    asked = []
    real = friction._beyond_friction_cone
    try:
        friction._beyond_friction_cone = lambda *a: asked.append(real(*a)) or asked[-1]
        for d in rng.normal(size=(200, 6)):
            friction.friction_damper(d / np.linalg.norm(d), normals, 0.3)
    finally:
        friction._beyond_friction_cone = real
    assert sum(asked) >= len(asked) // 5 > 0
