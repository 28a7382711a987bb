"""The transition rules' damper on the exact friction cone under a turn (issue 8, pfplan/damper_many.py).

A contact of a part turning in the plane (x, y, rz; scales 1, 1, 0.5) on a wall of normal -x: its generalized
friction tangent is not the round cone's, so the round (widened) cone of half-angle ``atan(mu)`` about the
normal and the exact cone ``cone(N + mu T, N - mu T)`` disagree on whether a push sticks. The cases below
are derived by hand from ``v = delta + lam N + beta T`` and Coulomb's ``|beta| <= mu lam``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from pfplan.damper_motion import DamperMotion
from pfplan.exact_cones import friction_rays_at, friction_tangents_at
from pfplan.damper_many import exact_damper_many, exact_damper_table, widened_damper_many
from pfplan.friction import contact_generators, friction_damper
from pfplan.operators import held_tangents
from tests.test_exact_cones import corner_on_floor

MU = 0.5
DOFS = ("x", "y", "rz")
SCALES = np.array([1.0, 1.0, 0.5])


def wall_contact(p):
    """``N`` and ``T`` of a contact at world point ``p`` on a wall of normal -x, tangent +y, at q = 0."""
    return contact_generators(DOFS, SCALES, np.zeros(3), np.asarray(p, float), np.array([-1.0, 0, 0]),
                              np.array([0.0, 1.0, 0.0]))


def test_a_push_without_torque_on_a_turned_contact_turns_the_part_where_the_round_cone_sticks():
    """Contact at (0.5, 0, 0): ``N = (-1, 0, 0)``, ``T = (0, 1, 1)``. The push ``delta = (1, -0.3, 0)`` is 16.7 deg off
    ``-N``, inside ``atan(0.5) = 26.6`` deg: the round cone holds it. The exact cone holds only forces with equal
    y and rz shares; the contact point held instead (``N . v = T . v = 0``): ``lam = 1``, ``beta = 0.15 <= mu lam``,
    ``v = (0, -0.15, 0.15)``: the part turns about the contact point."""
    N, T = wall_contact([0.5, 0.0, 0.0])
    assert np.allclose(N, [-1, 0, 0]) and np.allclose(T, [0, 1, 1])
    delta = np.array([1.0, -0.3, 0.0])
    v_round, _, _ = friction_damper(delta, N[None], MU)
    assert np.allclose(v_round, 0.0)
    v, f, act = friction_damper(delta, N[None], MU, T[None])
    assert np.allclose(v, [0.0, -0.15, 0.15]) and act == (0,)
    V, F, active = exact_damper_many(delta[None], N, T, MU)
    assert np.allclose(V[0], [0.0, -0.15, 0.15]) and active[0]


def test_a_push_within_coulombs_cone_sticks_where_the_round_cone_slides():
    """Contact at (0.5, 0.2, 0): ``J^T n = (-1, 0, 0.2)``, ``J^T t = (0, 1, 0.5)``, over the scales
    ``(-1, 0, 0.4)`` and ``(0, 1, 1)``, ``nu = sqrt(1.16)``. The reaction ``N - 0.45 T`` is the world force
    ``a n + b t`` with ``b = -0.45 a``, inside Coulomb's cone (``0.45 < mu``): the exact cone holds it. It lies
    ``atan(0.675)`` = 34 deg from ``N``, past the round cone's 26.6 deg, where the widened damper slides."""
    N, T = wall_contact([0.5, 0.2, 0.0])
    nu = np.sqrt(1.16)
    assert np.allclose(N, np.array([-1, 0, 0.4]) / nu) and np.allclose(T, np.array([0, 1, 1]) / nu)
    delta = -(N - 0.45 * T)
    assert np.degrees(np.arccos(-delta @ N / np.linalg.norm(delta))) == pytest.approx(34.0, abs=0.1)
    v_round, _, _ = friction_damper(delta, N[None], MU)
    assert np.linalg.norm(v_round) > 0.1
    v, _, _ = friction_damper(delta, N[None], MU, T[None])
    assert np.allclose(v, 0.0)
    V, _, active = exact_damper_many(delta[None], N, T, MU)
    assert np.allclose(V, 0.0) and active[0]
    # past Coulomb's cone (b = -0.55 a) it slips along +T, the friction -mu lam opposing it, the contact kept
    v, f, act = friction_damper(-(N - 0.55 * T), N[None], MU, T[None])
    assert np.linalg.norm(v) > 1e-3 and abs(v @ N) < 1e-9 and v @ T > 0 and act == (0,)
    lam = float(f @ N - (f @ T) * (N @ T) / (T @ T)) / float(1 - (N @ T) ** 2 / (T @ T))
    assert np.allclose(f, lam * (N - MU * T))


@pytest.mark.parametrize("in_plane", [False, True])
def test_the_many_directions_damper_is_the_exact_damper_row_by_row(in_plane):
    """Random contacts (``N . T != 0``, ``|T| != 1``) and directions, all over or in the fan's plane (where it sticks)."""
    rng = np.random.default_rng(5)
    sticks = 0
    for _ in range(40):
        N = rng.normal(size=3)
        N /= np.linalg.norm(N)
        T = rng.normal(size=3) * rng.uniform(0.2, 2.0)
        mu = rng.uniform(0.05, 0.8)
        c = rng.normal(size=(150, 3))
        D = c[:, :1] * N + c[:, 1:2] * T if in_plane else c
        D /= np.linalg.norm(D, axis=1, keepdims=True)
        V, F, active = exact_damper_many(D, N, T, mu)
        for j, d in enumerate(D):
            v, f, act = friction_damper(d, N[None], mu, T[None])
            assert np.allclose(V[j], v, atol=1e-9) and np.allclose(F[j], f, atol=1e-9) and active[j] == bool(act)
            sticks += np.linalg.norm(v) <= 1e-9
    assert (sticks > 500) if in_plane else (sticks == 0)  # one contact's fan is two-dimensional in three dofs


@pytest.mark.parametrize("m, convex", [(2, False), (3, False), (2, True), (3, True)])
def test_the_table_of_several_contacts_is_the_exact_damper_row_by_row(m, convex):
    """Every mode solved for all directions at once (:func:`exact_damper_table`) against :func:`friction_damper`
    direction by direction: the same motions, reactions and kept contacts, sticking included."""
    rng = np.random.default_rng(7 + m)
    sticks = 0
    for _ in range(8):
        N = rng.normal(size=(m, 3))
        N /= np.linalg.norm(N, axis=1, keepdims=True)
        T = rng.normal(size=(m, 3)) * rng.uniform(0.2, 2.0)
        mu = rng.uniform(0.05, 0.8)
        D = rng.normal(size=(150, 3))
        D /= np.linalg.norm(D, axis=1, keepdims=True)
        V, F, active = exact_damper_table(D, N, T, mu, convex)
        for j, d in enumerate(D):
            v, f, act = friction_damper(d, N, mu, T, convex)
            assert np.allclose(V[j], v, atol=1e-9) and np.allclose(F[j], f, atol=1e-9) and active[j] == tuple(act)
            sticks += np.linalg.norm(v) <= 1e-9
    assert (sticks == 0) if convex else (sticks > 50)  # a convex formation slides on one contact, a plane fan


def test_the_tangents_are_those_of_the_force_regions_rays():
    """``N +- mu T`` of :func:`friction_tangents_at` are :func:`friction_rays_at`'s rays (the corner on a floor)."""
    c = corner_on_floor()
    q = np.zeros(3)
    T = friction_tangents_at([c], q)
    N = c.normal_at(q)
    rays = friction_rays_at([c], q, MU)
    mine = np.vstack([N + MU * T[0], N - MU * T[0]])
    assert sorted(mine.round(12).tolist()) == sorted(rays.round(12).tolist())


def test_a_contact_whose_friction_acts_along_two_tangents_has_no_single_tangent():
    """x, y, z, rz: the friction along z acts too; the exact damper takes one tangent a contact, so none."""
    c = dataclasses.replace(corner_on_floor(), dofs=("x", "y", "z", "rz"), scales=np.ones(4))
    assert friction_tangents_at([c], np.zeros(4)) is None


def _part(dofs, friction):
    """A partition whose hypothesis 1 turns, with one contact at its sample 0 (its tangent: a corner on a floor)."""
    rot = tuple(d.startswith("r") for d in dofs)
    task = SimpleNamespace(friction=friction, rotational=rot, n=len(dofs))
    c = dataclasses.replace(corner_on_floor(), dofs=dofs, scales=np.ones(len(dofs)))
    hyp = SimpleNamespace(rotates=True, is_free=False, contacts=[c], points=np.zeros((1, len(dofs))))
    tree = SimpleNamespace(query=lambda q, p: (0.0, 0))
    cs = SimpleNamespace(hypotheses={1: hyp}, trees={1: tree}, U=np.ones(len(dofs)))
    return SimpleNamespace(task=task, cs=cs, contacts_held=lambda sp, h: None)


def test_the_exact_damper_is_taken_only_with_friction_and_a_turn_below_six_dofs():
    """Translations and six dofs keep the widened damper (their plans unchanged), as does a task without friction."""
    assert held_tangents(_part(("x", "y", "rz"), 0.3), 0, 1, np.zeros(3)) is not None
    assert held_tangents(_part(("x", "y", "rz"), 0.0), 0, 1, np.zeros(3)) is None
    assert held_tangents(_part(("x", "y", "z"), 0.3), 0, 1, np.zeros(3)) is None
    assert held_tangents(_part(("x", "y", "z", "rx", "ry", "rz"), 0.3), 0, 1, np.zeros(6)) is None


def test_the_motion_table_takes_the_exact_cone_when_given_tangents_and_the_widened_one_else():
    """One contact on the exact cone: a push the round cone holds stays held (row 0, which the exact cone alone
    would turn about the contact point: :data:`pfplan.damper_motion.ROUND_STICKS`); where the round cone slides the
    part (row 3, 45 deg off ``-N``) the exact cone's motion is taken, not the round one's."""
    N, T = wall_contact([0.5, 0.0, 0.0])
    hyp = SimpleNamespace(surfaces=(0,), convex=False)
    D = np.array([[1.0, -0.3, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [1.0, -1.0, 0.0]])
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    widened = DamperMotion.of(hyp, N[None], D, {frozenset({0}): 1}, MU)
    V, F, _ = widened_damper_many(D, N, MU)
    assert np.array_equal(widened.V, V) and np.array_equal(widened.F, F)  # bit for bit, as before
    exact = DamperMotion.of(hyp, N[None], D, {frozenset({0}): 1}, MU, tangents=T[None])
    assert not exact.moving[2] and not exact.moving[0] and not widened.moving[0]
    assert np.array_equal(exact.F[0], -D[0]) and exact.kept_hypothesis[0] == 1
    assert np.linalg.norm(friction_damper(D[0], N[None], MU, T[None])[0]) > 0.1  # the exact cone alone turns it
    v, _, _ = friction_damper(D[3], N[None], MU, T[None])
    assert widened.moving[3] and np.allclose(exact.V[3], v, atol=1e-12)
    assert not np.allclose(exact.V[3], widened.V[3], atol=1e-3)
    # two contacts: each row is friction_damper's exact answer
    N2, T2 = wall_contact([0.5, 0.2, 0.0])
    two = DamperMotion.of(SimpleNamespace(surfaces=(0, 1), convex=False), np.stack([N, N2]), D, {}, MU,
                          tangents=np.stack([T, T2]))
    for j, d in enumerate(D):
        v, _, act = friction_damper(d, np.stack([N, N2]), MU, np.stack([T, T2]))
        assert np.allclose(two.V[j], v, atol=1e-12)
        assert two.kept_hypothesis[j] == -1 and frozenset(act) in {k for k, js in two.by_kept.items() if j in js}


@pytest.mark.slow  # one analysis of the turning block with friction, about 10-20 s
def test_a_turning_blocks_rest_test_and_transition_damper_take_the_exact_cone():
    """The block-in-a-corner fixture with friction 0.3: ``comes_to_rest`` and the transition model's damper are the
    exact damper's at each state's SP configuration, and on some (state, direction) that differs from the round one."""
    from pfplan.operators import held_normals
    from pfplan.pipeline import analyse
    from pfplan.spec import load_task

    fixture = Path(__file__).resolve().parent / "data" / "rotation" / "block_corner_rz.yaml"
    task = dataclasses.replace(load_task(str(fixture)), friction=0.3)
    an = analyse(task)
    part, space = an.partition, an.space
    D = part.dirs.vectors[::7]
    differ = 0
    for s in part.states:
        if s.null_force:
            continue
        q_s = part.sp_configuration(s.sp)
        for d in D:
            exact = rnd = False
            for h in s.hypotheses:
                normals, tangents = held_normals(part, s.sp, h, q_s), held_tangents(part, s.sp, h, q_s)
                assert tangents is not None and tangents.shape == normals.shape
                convex = an.cs.hypotheses[h].convex
                held = np.linalg.norm(friction_damper(d, normals, 0.3, None, convex)[0]) < 1e-6
                exact |= np.linalg.norm(friction_damper(d, normals, 0.3, tangents, convex)[0]) < 1e-6
                exact |= len(normals) == 1 and held  # one contact: the round cone's hold kept (ROUND_STICKS)
                rnd |= held
            assert space.comes_to_rest(s.name, d) == exact
            differ += exact != rnd
    assert differ > 0


@pytest.mark.slow  # one analysis of peg_tilt_3dof, about 20 s
def test_peg_tilt_3dofs_wedging_command_is_held_as_on_the_round_cone():
    """Branch ``damp8b``'s trace of damping trial 9 (seed 1): in ``dfD`` (the peg's lower left corner on the rim's
    wall, its SP ``df`` without the formation of that corner with the shoulder's edge) the exact cone alone turns
    the peg about its corner under ``(-0.967, -0.216, -0.136)``, into the shoulder's edge; the model had it reach
    ``dfhD`` and the planner chose it (a wedge no state explained, until the run's end). Held, as the round cone
    holds it, it may stop the part and leads to no other SP."""
    from pfplan.spec import load_task
    from pfplan.pipeline import analyse

    task = load_task(str(Path(__file__).resolve().parents[1] / "tasks" / "peg_tilt_3dof.yaml"))
    an = analyse(task)
    d = np.array([-0.967, -0.216, -0.136])
    j = int(an.partition.dirs.nearest(d / np.linalg.norm(d))[0])
    assert an.space.comes_to_rest("dfD", an.partition.dirs.vectors[j])
    sp = an.partition.state("dfD").sp
    assert not any(mask[j] for c, mask in an.model.successors["dfD"].items() if an.partition.state(c).sp != sp)


def test_the_workspace_rule_asks_the_widened_motion_of_one_contact_on_the_exact_cone_too():
    """peg_hole_ry's ``abcABC`` (its SP at the workspace's -x face), the peg's corner on the rim's top:
    ``N = (0, 0.981, 0.196)``, ``T = (-0.981, 0, 0)``. Pushed down and out, ``(-0.194, -0.981, 0.003)``, the exact cone
    turns the peg about the corner (no motion along x), the round cone slides it out along -x, and so did the hybrid
    spec (trial 13 of seed 1 left the workspace): the direction leaves the workspace."""
    from pfplan.operators import _leaving

    N, T = np.array([0.0, 0.981, 0.196]), np.array([-0.981, 0.0, 0.0])
    D = np.array([[-0.194, -0.981, 0.003], [0.194, -0.981, 0.003]])
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    unit = N / np.linalg.norm(N)
    dm = DamperMotion.of(SimpleNamespace(surfaces=(1,), convex=False), unit[None], D, {frozenset({1}): 2}, 0.25,
                         tangents=(T / np.linalg.norm(N))[None])
    assert np.array_equal(dm.widened, widened_damper_many(D, unit, 0.25)[0])
    assert abs(dm.V[0, 0]) < 1e-9 and dm.widened[0, 0] < -0.01  # the exact turn stays, the round slide goes out
    s = SimpleNamespace(null_force=False, hypotheses=(2,))
    out = _leaving(s, np.array([[-1.0, 0.0, 0.0]]), D, lambda h: dm, np.sin(np.radians(1.0)))
    assert out.tolist() == [True, False]
    assert DamperMotion.of(SimpleNamespace(surfaces=(1,), convex=False), unit[None], D, {}, 0.25).widened is None
