"""The generalized damper with Coulomb friction (pfplan/friction.py): its law, its limit at
mu = 0, and a rollout on the block in the corner where a push inside the friction cone sticks
and one outside slides, as the planner's transition model says."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import ROOT
from damper_world import DamperWorld
from pfplan.cones import damper, project_cone
from pfplan.friction import friction_damper, in_friction_cone, widened_tangents
from pfplan.pipeline import analyse
from pfplan.spec import load_task

coord = st.floats(-1, 1, allow_nan=False)


def _unit(v) -> np.ndarray | None:
    v = np.asarray(v, float)
    n = np.linalg.norm(v)
    return v / n if n > 1e-3 else None


def _draw(data, n: int, m: int):
    """Unit normals (m, n), unit command (n,), tangents (m, n) not orthogonal to the normals."""
    vecs = [_unit(data.draw(st.lists(coord, min_size=n, max_size=n))) for _ in range(2 * m + 1)]
    if any(v is None for v in vecs):
        return None
    N, T = np.array(vecs[:m]), np.array(vecs[m + 1:])
    if np.any(np.abs(T @ N.T) > 0.9):  # a tangent image must not be a normal's, its own or another's
        return None  # (another contact's: test_a_tangent_along_another_contacts_normal_is_taken_to_stick)
    return N, vecs[m], T * 1.5


@settings(max_examples=300, deadline=None, derandomize=True)
@given(data=st.data(), n=st.integers(2, 3), m=st.integers(1, 3), convex=st.booleans())
def test_without_friction_it_is_the_frictionless_damper(data, n, m, convex):
    """At mu = 0 the answer is the frictionless one bit for bit; at mu = 1e-12 the friction code
    itself (widened cone, and exact cone with arbitrary tangents) gives it to 1e-6."""
    drawn = _draw(data, n, m)
    if drawn is None:
        return
    N, delta, T = drawn
    v0, f0, act0 = damper(delta, N, convex)
    v, f, act = friction_damper(delta, N, 0.0, convex=convex)
    assert np.array_equal(v, v0) and np.array_equal(f, f0) and act == act0
    tiny = 1e-12
    facing = len(N) > 1 and np.min(N @ N.T) < -1.0 + 1e-9  # two opposed normals: their cones face
    for tangents in (None, T):
        v, f, _ = friction_damper(delta, N, tiny, tangents, convex)
        if np.linalg.norm(v0) < 1e-6:  # pressed into the cone: both at rest
            assert np.linalg.norm(v) < 1e-6
        elif not facing:  # facing cones, however narrow, may hold every push into them (the
            # module's conservative reading of wedging): no frictionless limit to compare with
            assert np.allclose(v, v0, atol=1e-6), (tangents is None, v, v0)


@pytest.mark.xfail(strict=True, reason="a known limit of the exact cone: a contact's tangent along another contact's "
                   "normal makes the stick mode's reaction columns dependent, its least-squares reaction mixes normal and "
                   "tangential forces past mu, no mode is consistent and the part is taken to stick")
def test_a_tangent_along_another_contacts_normal_is_taken_to_stick():
    """Found by the property test above (its example depends on what ran before it in the session): two contacts
    with normals y and z, each one's tangent the other's normal, pushed along (1, -1, -1) / sqrt(3). Without friction
    the part slides along x; at mu = 1e-12 with those tangents the exact cone holds it (v = 0). The widened cone (no
    tangents) slides as without friction."""
    N = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    delta = np.array([1.0, -1.0, -1.0]) / np.sqrt(3.0)
    T = 1.5 * N[::-1]
    v0, _, _ = damper(delta, N, False)
    assert np.allclose(v0, [1 / np.sqrt(3.0), 0.0, 0.0])
    assert np.allclose(friction_damper(delta, N, 1e-12, None, False)[0], v0, atol=1e-6)
    assert np.allclose(friction_damper(delta, N, 1e-12, T, False)[0], v0, atol=1e-6)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(data=st.data(), n=st.integers(2, 3), m=st.integers(1, 3), mu=st.floats(0.05, 1.0))
def test_the_widened_damper_obeys_coulomb(data, n, m, mu):
    """Stuck: -delta in the friction cone. Sliding: no penetration, the kept contacts tangent,
    the reaction the frictionless normal forces plus friction mu * Lam opposing the motion."""
    drawn = _draw(data, n, m)
    if drawn is None:
        return
    N, delta, _ = drawn
    v, f, active = friction_damper(delta, N, mu)
    assert np.allclose(v - delta, f, atol=1e-12)
    if np.linalg.norm(v) <= 1e-9:
        assert in_friction_cone(f, N, mu)
        return
    assert np.all(N @ v >= -1e-7)
    assert all(abs(N[k] @ v) <= 1e-7 for k in active)
    normal = project_cone(-delta, N)  # the frictionless normal forces
    friction = f - normal
    if np.linalg.norm(normal) > 1e-9:
        assert np.linalg.norm(friction) > 0
        assert np.allclose(friction / np.linalg.norm(friction), -v / np.linalg.norm(v), atol=1e-6)
    assert v @ f <= 1e-9  # dissipative


@settings(max_examples=300, deadline=None, derandomize=True)
@given(a=st.floats(0, 2 * np.pi), b=st.floats(0, 2 * np.pi), c=st.floats(0, 2 * np.pi), mu=st.floats(0.0, 1.0),
       two=st.booleans())
def test_in_the_plane_the_widened_and_the_exact_cones_agree(a, b, c, mu, two):
    """2 translations: the widened cone is exact, so it equals the exact cone of tangents at 90
    degrees, solved by the other method (modes rather than the shortened frictionless motion)."""
    N = np.array([[np.cos(a), np.sin(a)], [np.cos(b), np.sin(b)]])[: 2 if two else 1]
    delta = np.array([np.cos(c), np.sin(c)])
    T = np.array([[-n[1], n[0]] for n in N])
    v_w, f_w, _ = friction_damper(delta, N, mu)
    v_e, f_e, _ = friction_damper(delta, N, mu, T)
    assert np.allclose(v_w, v_e, atol=1e-7) and np.allclose(f_w, f_e, atol=1e-7)


def test_one_contact_slides_exactly_outside_atan_mu():
    mu = 0.3
    N = np.array([[0.0, 1.0]])
    for deg in np.linspace(0.5, 89.5, 179):
        a = np.radians(deg)
        delta = np.array([np.sin(a), -np.cos(a)])
        v, f, _ = friction_damper(delta, N, mu)
        if a < np.arctan(mu) - 1e-9:
            assert np.allclose(v, 0) and np.allclose(f, -delta)
        else:  # v = delta + lam (N - mu s), lam = cos a, s the slip direction
            assert np.allclose(v, [max(0.0, np.sin(a) - mu * np.cos(a)), 0.0], atol=1e-12)
            assert np.allclose(f, np.cos(a) * (N[0] - mu * np.array([1.0, 0.0])), atol=1e-12) or np.allclose(v, 0)


def test_widened_tangents_span_the_complement():
    N = np.array([1.0, 2.0, 2.0]) / 3
    B = widened_tangents(N)
    assert B.shape == (2, 3) and np.allclose(B @ N, 0) and np.allclose(B @ B.T, np.eye(2))


# ----------------------------------------------------------------------------- rollout

MU = 0.3


class FrictionWorld(DamperWorld):
    """The damper world with the task's Coulomb friction in the damper."""

    def motion(self, delta, contacts=None):
        ks = sorted(self.contacts if contacts is None else contacts)
        N = self.normals[ks].reshape(-1, len(self.q))
        v, f, _ = friction_damper(delta, N, MU, convex=self.convex.get(frozenset(ks), False))
        return v, f


@pytest.fixture(scope="module")
def rough_corner():
    task = dataclasses.replace(load_task(ROOT / "tasks" / "block_corner_2d.yaml"), friction=MU, source=None)
    return analyse(task)


def _on_floor(an) -> FrictionWorld:
    cs = an.cs
    floor = cs.hypotheses[cs.index("a")]
    q = floor.points[np.argmin(np.abs(floor.points[:, 0] - 0.08))]  # mid-floor, far from the wall
    return FrictionWorld(an, q, floor.surfaces)


@pytest.mark.parametrize("deg", [-12.0, -5.0, 0.0, 8.0, 15.0])
def test_pushed_inside_the_friction_cone_the_block_sticks_and_the_model_calls_it_a_jam(rough_corner, deg):
    an = rough_corner
    a = np.radians(deg)  # from straight down, inside atan(0.3) = 16.7 deg
    space = an.space
    j = int(space.dirs.nearest(np.array([np.sin(a), -np.cos(a)]))[0])
    delta = space.dirs.vectors[j]
    w = _on_floor(an)
    q0 = w.q.copy()
    for _ in range(50):
        w.step(delta, 0.2 * float(np.min(an.cs.U)))
    assert np.allclose(w.q, q0) and np.allclose(w.reaction, -delta)
    s = space.classify(*w.observe())
    assert s is not None and s.name == "aA"
    assert an.model.jam["aA"][j]


@pytest.mark.parametrize("deg", [-50.0, -35.0, 30.0, 60.0])
def test_pushed_outside_it_the_block_slides_by_the_shortened_motion_and_the_model_agrees(rough_corner, deg):
    """Past atan(mu) + U_phi (16.7 + 9.7 deg) from the normal: it slides, and the model knows."""
    an = rough_corner
    w, delta, j, slid, step = _push(an, deg)
    a = np.arctan2(delta[0], -delta[1])
    assert abs(slid[1]) < 1e-9  # along the floor
    assert slid[0] == pytest.approx(np.sign(a) * (abs(np.sin(a)) - MU * np.cos(a)) * step, rel=1e-6)
    s = an.space.classify(*w.observe())
    assert s is not None and s.name == "aA"
    assert not an.model.jam["aA"][j]
    # frictionless, the same push slides farther: friction only shortens the motion
    v0, _, _ = damper(delta, w.normals[sorted(w.contacts)])
    assert np.linalg.norm(slid) < np.linalg.norm(v0) * step
    # the model's damper motion of the floor hypothesis is the same shortened motion
    v_model, _, _ = friction_damper(delta, an.cs.normals_near(an.cs.index("a"), w.q), MU)
    assert np.allclose(v_model * step, slid, atol=1e-12)


@pytest.mark.parametrize("deg", [-24.0, 20.0])
def test_between_the_friction_angle_and_the_sensing_margin_it_slides_but_the_model_counts_a_jam(rough_corner, deg):
    """The paper's rule takes any direction within U_phi of the normal for a possible normal
    (DESIGN.md §4), so the jam set is the friction cone widened by U_phi: conservative."""
    an = rough_corner
    w, delta, j, slid, _ = _push(an, deg)
    assert abs(slid[0]) > 0 and an.model.jam["aA"][j]


def test_the_jam_band_is_the_friction_angle_plus_the_force_angle(rough_corner):
    an = rough_corner
    D = an.space.dirs.vectors
    off = np.degrees(np.abs(np.arctan2(D[:, 0], -D[:, 1])))  # from straight down
    band = np.degrees(np.arctan(MU) + an.task.uncertainty.force_angle) + np.degrees(an.partition.dirs.spacing)
    jam = an.model.jam["aA"]
    assert jam[off < band - 2 * np.degrees(an.partition.dirs.spacing)].all() and not jam[off > band].any()


def _push(an, deg: float):
    """One damper step on the floor under the candidate direction nearest ``deg`` from straight down."""
    a = np.radians(deg)
    j = int(an.space.dirs.nearest(np.array([np.sin(a), -np.cos(a)]))[0])
    delta = an.space.dirs.vectors[j]
    w = _on_floor(an)
    q0 = w.q.copy()
    step = 0.2 * float(np.min(an.cs.U))
    w.step(delta, step)
    return w, delta, j, w.q - q0, step


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 3), st.floats(0.05, 1.5), st.integers(0, 10_000))
def test_widened_damper_many_is_the_damper_row_by_row(n, mu, seed):
    """The vectorised one-contact damper the transition model uses gives, for every direction,
    the motion, reaction and kept contact of ``friction_damper`` (directions on the sphere, a few
    on the friction cone's edge, where stick and slide meet)."""
    from pfplan.damper_many import widened_damper_many

    rng = np.random.default_rng(seed)
    g = rng.normal(size=n)
    g /= np.linalg.norm(g)
    D = rng.normal(size=(200, n))
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    t = widened_tangents(g)[0]
    edge = -(g + mu * t) / np.linalg.norm(g + mu * t)
    D = np.vstack([D, edge, -g, g])
    V, F, active = widened_damper_many(D, g, mu)
    for k, d in enumerate(D):
        v, f, act = friction_damper(d, g[None], mu)
        assert np.allclose(V[k], v, atol=1e-12, rtol=0) and np.allclose(F[k], f, atol=1e-12, rtol=0), k
        assert bool(active[k]) == (act == (0,)), (k, act)
