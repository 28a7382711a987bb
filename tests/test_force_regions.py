"""Force regions from the cones' geometry: the arrangement, labels against an independent cone angle,
the small regions of the 3-D corner's vertex SP."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from conftest import ROOT, analysis
from pfplan.arrangement import build_arrangement, locate
from pfplan.directions import candidate_directions
from pfplan.force_regions import boundary_circles, force_regions, witness_directions


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _angle_to_cone(D: np.ndarray, G: np.ndarray) -> np.ndarray:
    """Angle of unit directions D (k, 3) to cone(G), G (1 to 3 independent generators), computed
    from the cone's faces (not by the NNLS projection the planner uses)."""
    G = _unit(G)
    best = np.arccos(np.clip(D @ G.T, -1, 1)).min(axis=1)
    for i in range(len(G)):
        for j in range(i + 1, len(G)):
            m = _unit(np.cross(G[i], G[j]))
            p = D - np.outer(D @ m, m)
            on_arc = (np.cross(G[i], p) @ m >= 0) & (np.cross(p, G[j]) @ m >= 0)
            best = np.where(on_arc, np.minimum(best, np.arcsin(np.clip(np.abs(D @ m), 0, 1))), best)
    if len(G) == 3:
        lam = np.linalg.solve(G.T, D.T).T
        best = np.where(np.all(lam >= 0, axis=1), 0.0, best)
    return best


def _direct_labels(D, generators, alpha):
    """Force-label bit masks of D, and whether each direction is within 1e-6 rad of a region's boundary."""
    lab = np.zeros(len(D), dtype=np.int64)
    near = np.zeros(len(D), bool)
    for h, G in generators.items():
        a = _angle_to_cone(D, G)
        lab |= (a <= alpha).astype(np.int64) << h
        near |= np.abs(a - alpha) < 1e-6
    return lab, near


def _random_directions(rng, k):
    return _unit(rng.normal(size=(k, 3)))


def _cone(rng, k, spread):
    """``k`` unit generators spread about a random axis."""
    axis = _unit(rng.normal(size=3))
    return _unit(axis + spread * rng.normal(size=(k, 3)))

# ------------------------------------------------------------------ the arrangement


@settings(max_examples=40, deadline=None, derandomize=True)
@given(seed=st.integers(0, 10**6), count=st.integers(1, 8))
def test_an_arrangement_of_random_circles_is_a_map_of_the_sphere(seed, count):
    """V - E + F = 2, and every half-edge's witness lies in that half-edge's face."""
    rng = np.random.default_rng(seed)
    arr = build_arrangement(_random_directions(rng, count), rng.uniform(0.05, 1.5, size=count))
    assert len(arr.vertices) - len(arr.arc_circle) + arr.faces == 2
    assert np.array_equal(locate(arr, arr.witness), arr.face)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(seed=st.integers(0, 10**6), sizes=st.lists(st.integers(1, 3), min_size=1, max_size=4),
       alpha=st.floats(0.03, 0.7))
def test_random_cones_give_a_map_of_the_sphere(seed, sizes, alpha):
    """Caps and bands touch where a band meets its end caps (tangent circles, in floating point
    a hair apart or across): the arrangement is still a map, V - E + F = 2."""
    rng = np.random.default_rng(seed)
    parts = [boundary_circles(_cone(rng, k, 0.6), alpha) for k in sizes]
    arr = build_arrangement(np.vstack([c for c, _ in parts]), np.concatenate([r for _, r in parts]))
    assert len(arr.vertices) - len(arr.arc_circle) + arr.faces == 2
    assert np.array_equal(locate(arr, arr.witness), arr.face)


def test_the_corner_cones_give_tangent_circles_and_a_map_of_the_sphere():
    """Caps, bands and the octant of the 3-D corner (the boundaries touch where a band meets its end caps)."""
    alpha = 0.17
    x, y, z = np.eye(3)
    cones = [[x], [y], [z], [x, y], [x, z], [y, z], [x, y, z]]
    parts = [boundary_circles(np.array(g), alpha) for g in cones]
    arr = build_arrangement(np.vstack([c for c, _ in parts]), np.concatenate([r for _, r in parts]))
    assert len(arr.radii) == 9  # three caps, and six band sides (the octant's sides are among them)
    assert (len(arr.vertices), len(arr.arc_circle), arr.faces) == (36, 72, 38)


# ------------------------------------------------------------------ regions against direct labels


@settings(max_examples=40, deadline=None, derandomize=True)
@example(seed=985, sizes=[2, 1], u_phi=0.125, mu=0.0)  # a band's end caps a hair across its sides
@given(seed=st.integers(0, 10**6), sizes=st.lists(st.integers(1, 3), min_size=1, max_size=3),
       u_phi=st.floats(0.05, 0.5), mu=st.sampled_from([0.0, 0.2]))
def test_regions_hold_the_directions_of_their_label_and_every_label_has_one(seed, sizes, u_phi, mu):
    rng = np.random.default_rng(seed)
    generators = {h + 1: _cone(rng, k, 0.6) for h, k in enumerate(sizes)}
    for G in generators.values():
        if len(G) == 3:
            assume(abs(np.linalg.det(G)) > 0.05)
        if len(G) >= 2:
            assume(min(np.linalg.norm(np.cross(G[i], G[j])) for i in range(len(G)) for j in range(i)) > 0.05)
    mu_angle = float(np.arctan(mu))
    alpha = u_phi + mu_angle
    base = candidate_directions(3, 360)
    dirs = base.extended(witness_directions([generators], u_phi, mu_angle))
    fine = _random_directions(rng, 4000)
    dirs = dirs.extended(fine)
    regions = force_regions(generators, u_phi, mu_angle, dirs)
    assert regions.exact and regions.unwitnessed == 0
    # the caps and bands touch where a band meets its end caps: still a map of the sphere
    parts = [boundary_circles(G, alpha) for G in generators.values()]
    arr = build_arrangement(np.vstack([c for c, _ in parts]), np.concatenate([r for _, r in parts]))
    assert len(arr.vertices) - len(arr.arc_circle) + arr.faces == 2

    # every direction (the candidates, the witnesses, the fine sample) is in a region of its own label
    lab, near = _direct_labels(dirs.vectors, generators, alpha)
    assert np.array_equal(regions.labels[~near], lab[~near])
    held = np.zeros(len(dirs), int)
    for value, idx in regions.regions:
        assert value != 0
        ok = ~near[idx]
        assert np.all(lab[idx][ok] == value)
        held[idx] += 1
    assert np.all(held[lab != 0] == 1) and np.all(held[(lab == 0) & ~near] == 0)

    # every label a very dense sample meets is the label of a region
    dense = _random_directions(np.random.default_rng(seed + 1), 60000)
    dense_lab, dense_near = _direct_labels(dense, generators, alpha)
    met = set(np.unique(dense_lab[~dense_near]).tolist()) - {0}
    assert met <= {value for value, _ in regions.regions}


def test_two_caps_of_one_label_are_two_regions_that_do_not_touch():
    """A cone of two opposite generators: its directions are two caps, one label, two force states."""
    dirs = candidate_directions(3, 360)
    generators = {1: np.array([[1.0, 0, 0], [-1.0, 0, 0]])}
    dirs = dirs.extended(witness_directions([generators], 0.2, 0.0))
    regions = force_regions(generators, 0.2, 0.0, dirs)
    assert [value for value, _ in regions.regions] == [2, 2]
    assert regions.contiguous == frozenset()
    for _, idx in regions.regions:
        assert abs(np.mean(dirs.vectors[idx, 0])) > 0.9


# ------------------------------------------------------------------ the shipped 3-D corner


def test_block_corner_3d_has_30_states_and_79_edges_with_the_three_small_vertex_regions():
    """The vertex SP's regions where two edge bands overlap outside a face cap (about 0.006 sr each)."""
    an = analysis(str(ROOT / "tasks" / "block_corner_3d.yaml"))
    part = an.partition
    assert len(part.states) == 30
    assert an.cgraph.number_of_edges() == 79
    vertex = next(sp for sp in part.sps if sp.name == "abc")
    small = {}
    for s in part.states:
        names = frozenset(part.hypothesis_names(s))
        if s.sp == vertex.index and not s.null_force and len(names) == 3 and "abc" in names:
            small[names] = s
    assert set(small) == {frozenset({"ab", "ac", "abc"}), frozenset({"ab", "bc", "abc"}),
                          frozenset({"ac", "bc", "abc"})}
    for names, s in small.items():
        assert len(s.directions) >= 1
        # its neighbours in the SP: the null state, the face cap's state and the two single-edge states
        edges = sorted(e for e in names if len(e) == 2)
        face = ({edges[0][0], edges[0][1]} & {edges[1][0], edges[1][1]}).pop()
        expect = {frozenset({"free", "a", "b", "c", "ab", "ac", "bc", "abc"}), frozenset({face, *edges, "abc"}),
                  frozenset({edges[0], "abc"}), frozenset({edges[1], "abc"})}
        same_sp = {frozenset(part.hypothesis_names(part.state(t))) for t in an.cgraph[s.name]
                   if part.state(t).sp == vertex.index}
        assert same_sp == expect


def test_locating_a_direction_that_meets_no_circle_first_prints_no_numpy_warning():
    """`pfplan plan tasks/mesh_peg_hole.yaml` printed five numpy RuntimeWarnings (cos, sin and subtract of
    inf) from `locate`: the rows whose great circle crossed no circle are masked out, the arithmetic on
    them is not. The circles and the direction are the ones that analysis met (branch user12)."""
    import warnings

    c = np.array([[1.0, 2.2500519966628112e-11, -4.7369515718908931e-12],
                  [4.1448326253652634e-12, 1.0, -2.3684757859127357e-12],
                  [1.0, 2.2500519966628112e-11, -4.7369515718908931e-12],
                  [4.1448326253652634e-12, 1.0, -2.3684757859127357e-12],
                  [4.7369515718376013e-12, 2.3684757858931019e-12, 1.0],
                  [-4.7369515718376013e-12, -2.3684757858931019e-12, -1.0]])
    r = np.array([0.17, 0.17, 0.17, 0.17, 1.4007963267948966, 1.4007963267948966])
    p = np.array([[9.8558476691226549e-01, -1.6918234905123938e-01, 8.1699967012727150e-12]])
    arr = build_arrangement(c, r)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        face = locate(arr, p)
    assert face.shape == (1,) and 0 <= face[0] < arr.face.max() + 1
