"""Contact space: C-surfaces and formations from FCL sampling."""

from __future__ import annotations

import numpy as np
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import ROOT
from pfplan.contact_sampling import build_contact_space
from pfplan.spec import task_from_dict


def _narrow_slot(clearance: float):
    d = yaml.safe_load((ROOT / "tasks" / "peg_hole_2d.yaml").read_text())
    half = 0.005 + clearance / 2
    d["environment"][0].update(size=[0.06 - half, 0.010, 0.030], position=[-(half + (0.06 - half) / 2), -0.005, 0.0])
    d["environment"][1].update(size=[0.06 - half, 0.030, 0.030], position=[half + (0.06 - half) / 2, 0.005, 0.0])
    return task_from_dict(d, source=str(ROOT / "tasks" / "peg_hole_2d.yaml"))


def test_peg_hole_surfaces_and_formations():
    cs = build_contact_space(_narrow_slot(0.0004))
    names = {s.letter: (s.part_name, tuple(np.round(s.normal, 3))) for s in cs.surfaces}
    assert names == {"a": ("rim", (0.0, 1.0)), "b": ("rim", (1.0, 0.0)), "c": ("shoulder", (-1.0, 0.0)),
                     "d": ("bottom", (0.0, 1.0))}
    kinds = {h.name: h.convex for h in cs.hypotheses if len(h.surfaces) > 1}
    assert kinds == {"ab": True, "bd": False, "cd": False}  # the rim's edge, the slot's two bottom corners


def test_surfaces_whose_planes_cross_beyond_their_samples_form_no_formation():
    """Two surfaces whose sample sets come within the search radius, but whose planes cross
    where neither reaches (across a narrow slot), do not form a formation."""
    from pfplan.contact_space import Surface
    from pfplan.formations import find_formations
    from pfplan.features import MOVING, BasicContact
    from pfplan.fcl_scene import Scene

    task = _narrow_slot(0.000275)
    scene = Scene.from_task(task)
    step = np.array([0.000125, 0.000125])
    scales = np.ones(2)

    def contact(part, n_W, q):
        mov, env = scene.polytope(MOVING), scene.polytope(part)
        pair = (mov.support(-n_W, MOVING), env.support(n_W, part))
        return BasicContact.from_features(task.dofs, scales, mov, env, pair, q)

    rim_pts = np.c_[np.linspace(-0.004, -0.00015, 31), np.zeros(31)]
    rim_top = Surface("a", 0, "rim", np.array([0.0, 1.0]), rim_pts, np.array([0.0, 1.0, 0.0]),
                      contact(0, np.array([0.0, 1.0, 0.0]), rim_pts[0]))
    x_c = 0.0001375  # the shoulder's face: the peg touches it here, and not the rim
    sh_pts = np.c_[np.full(20, x_c), np.arange(20) * 0.000125]
    shoulder = Surface("c", 1, "shoulder", np.array([-1.0, 0.0]), sh_pts, np.array([-1.0, 0.0, 0.0]),
                       contact(1, np.array([-1.0, 0.0, 0.0]), sh_pts[0]))
    assert np.max(scene.penetration_many(np.array([[x_c, 0.0]]))) < 1e-9  # the crossing point is free
    assert find_formations(task, scene, [rim_top, shoulder], step, scales) == []
    # the same surfaces, sampled up to their crossing, do form one
    rim_top = Surface("a", 0, "rim", rim_top.normal, np.r_[rim_top.points, [[x_c, 0.0]]], rim_top.contact_W,
                      rim_top.contact)
    assert [f[0] for f in find_formations(task, scene, [rim_top, shoulder], step, scales)] == [(0, 1)]


def test_three_surfaces_meet_at_the_vertex_of_a_3d_corner():
    from conftest import analysis

    an = analysis(str(ROOT / "tasks" / "block_corner_3d.yaml"))
    forms = {h.name: h for h in an.cs.hypotheses if len(h.surfaces) > 1}
    assert set(forms) == {"ab", "ac", "bc", "abc"} and not any(h.convex for h in forms.values())
    assert np.allclose(forms["abc"].points[0], [0, 0, 0], atol=1e-6)
    for edge in ("ab", "ac", "bc"):  # each edge's set is closed: it ends at the vertex
        assert np.min(np.max(np.abs(forms[edge].points), axis=1)) < 1e-6
    goals = [s for s in an.partition.states if s.goal]
    assert [an.partition.hypothesis_names(s) for s in goals] == [["abc"]]


def test_normals_at_a_configuration_are_the_sampled_ones_and_those_of_the_feature_pairs(shipped):
    """Translational tasks: a hypothesis's normals at any of its configurations are the constant
    sampled ones, and the analytic normal ``J^T n_W`` of each surface's feature pair gives them too."""
    cs = shipped.cs
    rng = np.random.default_rng(0)
    for h in cs.hypotheses[1:]:
        assert len(h.contacts) == len(h.surfaces) == len(h.normals)
        for q in h.points[rng.choice(len(h.points), size=min(5, len(h.points)), replace=False)]:
            assert np.array_equal(h.normals_at(q), np.stack([cs.surfaces[k].normal for k in h.surfaces]))
            for contact, normal in zip(h.contacts, h.normals):
                assert np.allclose(contact.normal_at(q), normal, atol=1e-9)


def test_each_surface_sample_lies_on_the_constraint_of_its_feature_pair(shipped):
    cs = shipped.cs
    for s in cs.surfaces:
        g = np.array([s.contact.g(q) for q in s.points])
        assert np.all(g >= -1e-12) and np.all(g <= 1e-3 * float(np.max(cs.step))), s.letter
        assert s.contact.env.part == s.part


def test_the_normals_a_state_uses_are_the_sampled_ones_on_the_shipped_tasks(shipped):
    """What the operators and control specs take, each state's hypotheses' normals near its SP,
    is on translational tasks the one normal per surface that was sampled."""

    part, cs = shipped.partition, shipped.cs
    for s in part.states:
        q_hat = part.sp_configuration(s.sp)
        assert part.sp_of(q_hat) == s.sp
        for h in s.hypotheses:
            surfaces = cs.hypotheses[h].surfaces
            expected = np.stack([cs.surfaces[k].normal for k in surfaces]) if surfaces else np.zeros((0, cs.U.size))
            assert np.array_equal(cs.normals_near(h, q_hat), expected)


def test_labels_equal_the_query_of_every_hypothesis_on_the_shipped_tasks(shipped):
    """The labels skip a hypothesis whose samples' bounding box the U-box misses; they are those of
    asking every hypothesis's tree, one point at a time and in bulk, also on boxes that touch a
    sample's to the last bit."""
    cs = shipped.cs
    rng = np.random.default_rng(5)
    samples = np.vstack([h.points for h in cs.hypotheses[1:]])
    k = rng.integers(0, len(samples), 400)
    side = rng.choice([-1.0, 1.0], size=(400, len(cs.U)))
    touching = samples[k] + side * cs.U * (1.0 + rng.choice([-1e-12, 0.0, 1e-12, 1e-3], size=(400, 1)))
    spread = rng.uniform(cs.domain[:, 0] - cs.U, cs.domain[:, 1] + cs.U, size=(400, len(cs.U)))
    q = np.vstack([touching, spread, samples[k[:50]]])
    every = np.zeros(len(q), dtype=np.int64)
    for j in range(1, len(cs.hypotheses)):
        every |= (cs.box_distance(q, j) <= 1.0).astype(np.int64) << j
    free = np.zeros(len(q), bool)
    assert np.array_equal(cs.labels(q, free_mask=free) & ~1, every)
    assert np.array_equal([cs.labels(x[None], free_mask=free[:1])[0] & ~1 for x in q[::7]], every[::7])


def test_coarse_to_fine_grid_classification_matches_every_point_under_rotation():
    """With a rotational dof the sampling grid is classified by blocks settled from certified
    clearances (``classify_grid``); every point must come out as ``colliding_many`` says,
    for each part of a rotating task (peg tilted across the rim's corner, the hole, the bottom),
    and the blocks must have saved queries."""
    from pfplan.boundary_search import classify_grid
    from pfplan.fcl_scene import Scene
    from pfplan.spec import load_task

    task = load_task(ROOT / "tasks" / "peg_hole_3dof.yaml")
    scene = Scene.from_task(task)
    axes = [np.linspace(-0.0045, 0.0015, 41), np.linspace(-0.0045, 0.0015, 41), np.linspace(-0.06, 0.06, 21)]
    pts = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    for part in range(len(task.environment)):
        before = scene.queries
        fast = classify_grid(scene, part, axes, task.rotational, block=8)
        asked = scene.queries - before
        full = scene.colliding_many(pts, part).reshape(fast.shape)
        assert 0 < full.sum() < full.size  # the grid crosses this part's boundary
        assert np.array_equal(fast, full), (part, int(np.count_nonzero(fast != full)))
        assert asked < full.size / 2


def test_clearance_certificates_hold_for_random_motions():
    """A clearance c > 0 at q (apart by at least c) and c < 0 (overlapping by at least -c) must
    survive every motion that moves no point of the peg by more than |c| (the bound of
    ``Scene.motion_radius``)."""
    from pfplan.fcl_scene import Scene
    from pfplan.spec import load_task

    task = load_task(ROOT / "tasks" / "peg_hole_3dof.yaml")
    scene = Scene.from_task(task)
    rng = np.random.default_rng(3)
    Q = np.c_[rng.uniform(-0.005, 0.002, 400), rng.uniform(-0.005, 0.003, 400), rng.uniform(-0.2, 0.2, 400)]
    r = scene.motion_radius
    for part in range(len(task.environment)):
        c = scene.clearance_many(Q, part)
        assert (c > 0).any() and (c < 0).any()
        for q, ck in zip(Q[c != 0], c[c != 0]):
            # random motions with |dx, dy| + r |drz| just under |c|
            u = rng.normal(size=(20, 3))
            u /= (np.linalg.norm(u[:, :2], axis=1) + r * np.abs(u[:, 2]))[:, None]
            moved = q + 0.999 * abs(ck) * u
            assert np.all(scene.colliding_many(moved, part) == (ck < 0)), (part, q, ck)


def test_a_label_asks_the_oracle_only_for_points_without_contact_bits(corner):
    """The free bit of a label: set when a contact bit is, or the point itself is free; the oracle
    is asked only where no contact bit decided it, and the labels equal those with every point's
    collision given."""
    cs = corner.cs
    ws = np.asarray(corner.task.workspace)
    rng = np.random.default_rng(5)
    Q = ws[:, 0] + rng.random((400, 2)) * (ws[:, 1] - ws[:, 0])
    Q[:200] = rng.uniform(-0.002, 0.004, (200, 2))  # near the corner: labels with contact bits
    every = cs.labels(Q, free_mask=~cs.oracle.colliding_many(Q))
    before = cs.oracle.queries
    labels = cs.labels(Q)
    assert np.array_equal(labels, every)
    contact = (labels & ~1) != 0
    assert contact.sum() > 50 and (~contact).sum() > 50  # both kinds met
    assert cs.oracle.queries - before <= 2 * int((~contact).sum())  # the corner task has two parts


def test_a_label_holds_within_its_certified_margin():
    """label_margin gives the label of labels(), and every point within its margin (in q / U) has
    that label: the executor's memo of labels (Partition.label_of) rests on it."""
    from conftest import analysis

    an = analysis(str(ROOT / "tasks" / "peg_hole_2d.yaml"))
    cs, part = an.cs, an.partition
    ws = np.asarray(an.task.workspace)
    rng = np.random.default_rng(11)
    Q = ws[:, 0] + rng.random((300, 2)) * (ws[:, 1] - ws[:, 0])
    samples = np.vstack([h.points for h in cs.hypotheses[1:]])  # round the C-surfaces: frontiers
    Q[:200] = samples[rng.choice(len(samples), 200)] + rng.uniform(-2, 2, (200, 2)) * cs.U
    for j in range(1, len(cs.hypotheses)):  # the one-point distance is the k-d tree's, bit for bit
        tree = cs.box_distance(Q, j)
        assert np.array_equal(tree, [cs._chebyshev(x, j) for x in Q / cs.U])
    certified = 0
    for q in Q:
        label, margin = cs.label_margin(q)
        assert label == int(cs.labels(q[None])[0])
        if margin == 0:
            continue
        certified += 1
        # points towards the margin's edge, along random directions and the axes
        steps = rng.uniform(-1, 1, (6, 2))
        steps = np.vstack([steps / np.abs(steps).max(axis=1, keepdims=True), np.eye(2), -np.eye(2)])
        near = q + 0.999 * margin * steps * cs.U
        assert np.all(cs.labels(near) == label)
        assert all(part.label_of(p) == label for p in near)
    assert certified > 100
    # and the margin is tight enough to matter: some point just beyond it has another label
    beyond = 0
    for q in Q[:200]:
        label, margin = cs.label_margin(q)
        if 0 < margin < 0.5:
            ring = q + (margin + 0.02) * np.vstack([np.eye(2), -np.eye(2)]) * cs.U
            beyond += int(np.any(cs.labels(ring) != label))
    assert beyond > 10


@settings(max_examples=40, deadline=None, derandomize=True)
@given(shape=st.tuples(st.integers(1, 7), st.integers(1, 7), st.integers(1, 7)), density=st.floats(0.0, 1.0),
       seed=st.integers(0, 2**32 - 1))
def test_a_cell_lattice_counts_and_meets_as_its_cells_do(shape, density, seed):
    """``CellLattice.count`` is the number of mask cells in an index box; ``meets`` answers, where it
    decides, what the Chebyshev distance to the nearest mask cell centre says (``< radius``), and
    leaves undecided only points with a cell centre near that edge."""
    from pfplan.cell_lattice import CellLattice

    rng = np.random.default_rng(seed)
    mask = rng.random(shape) < density
    origin, cell = rng.uniform(-1, 1, 3), rng.uniform(0.1, 0.5, 3)
    lat = CellLattice(origin, cell, mask)
    idx = np.argwhere(mask)
    lo = rng.integers(-2, np.array(shape) + 2, (50, 3))
    hi = lo + rng.integers(-1, 5, (50, 3))
    brute = [int(np.sum(np.all((idx >= a) & (idx <= b), axis=1))) for a, b in zip(lo, hi)]
    assert lat.count(lo, hi).tolist() == brute
    half = cell / 2 + rng.uniform(0.0, 1.0, 3)
    centres = origin + idx * cell
    x = (origin + rng.uniform(-3, np.array(shape) + 3, (200, 3)) * cell) / half
    # points exactly at the edge of a centre's box (the case the tolerance is for)
    if len(idx):
        x[:20] = centres[rng.integers(0, len(idx), 20)] / half + rng.choice([-1.0, 1.0], (20, 3))
    yes, undecided = lat.meets(x, half, 1.0 + 1e-9)
    d = (np.abs(x[:, None] - centres[None] / half).max(axis=2).min(axis=1) if len(idx)
         else np.full(len(x), np.inf))
    truth = d < 1.0 + 1e-9
    decided = ~undecided
    assert np.array_equal(yes[decided], truth[decided])
    assert not np.any(yes & undecided)
    assert np.all(np.abs(d[undecided] - 1.0) < 1e-5)  # undecided only at the edge
