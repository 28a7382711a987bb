"""The exact friction cone under a turn (issue 8, pfplan/exact_cones.py): ``N +- mu T``, not the round cone.

A corner of a part on a floor, dofs x, y, rz: the contact's friction acts along the floor in the plane
of motion only, so it adds at most ``mu`` times that tangent's small torque to the normal's. The round
cone of half-angle ``atan(mu)`` about the generalized normal admits readings with far more torque.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from pfplan.cones import angle_to_cone, angle_to_cone_all
from pfplan.contact_space import EXTREME_TOL
from pfplan.exact_cones import contact_rays, friction_rays_at
from pfplan.on_demand.cone_rays import extreme_rays_by_nnls
from pfplan.features import BasicContact, Feature
from pfplan.force_regions import inside

MU = 0.25
DOFS = ("x", "y", "rz")


def corner_on_floor(scales=(1.0, 1.0, 1.0)) -> BasicContact:
    """The part's corner (0.3, -0.2) in its frame on the floor y = -0.2 (normal +y), touching at q = 0."""
    return BasicContact(Feature(-1, "vertex", 0), Feature(0, "face", 0), DOFS, np.asarray(scales, float), "face-env",
                        np.array([0.3, -0.2, 0.0]), np.array([0.0, -0.2, 0.0]), np.zeros(3),
                        np.array([0.0, 1.0, 0.0]))


def torque_share(f: np.ndarray) -> np.ndarray:
    f = np.atleast_2d(f)
    return np.abs(f[:, 2]) / np.linalg.norm(f, axis=1)


def test_a_corner_on_a_floor_has_the_two_rays_n_plus_minus_mu_t():
    """At q = 0: ``J^T n = (0, 1, 0.3)`` (the rz column is ``e_z x p = (0.2, 0.3, 0)``), ``J^T t = (1, 0, 0.2)``
    for the tangent along x, nothing for the one along z; both over ``nu = |(0, 1, 0.3)|``."""
    c = corner_on_floor()
    rays = friction_rays_at([c], np.zeros(3), MU)
    nu = np.sqrt(1.09)
    N, T = np.array([0.0, 1.0, 0.3]) / nu, np.array([1.0, 0.0, 0.2]) / nu
    expected = sorted(np.vstack([N + MU * T, N - MU * T]).round(12).tolist())
    assert sorted(rays.round(12).tolist()) == expected
    assert np.allclose(c.normal_at(np.zeros(3)), N)


def test_the_exact_cone_excludes_a_torque_share_the_round_cone_admits():
    """The round cone about N reaches a torque share of 0.51 (N is 73.3 deg from the rz axis, the cone's
    half-angle 14.0 deg); the exact one at most (0.3 + 0.2 mu) / |(mu, 1, 0.3 + 0.2 mu)| = 0.32."""
    c = corner_on_floor()
    rays = friction_rays_at([c], np.zeros(3), MU)
    N = c.normal_at(np.zeros(3))
    assert torque_share(rays).max() == pytest.approx(0.35 / np.sqrt(0.0625 + 1 + 0.35 ** 2))
    w = np.array([0.0, 0.0, 1.0]) - N[2] * N
    w /= np.linalg.norm(w)
    a = 0.9 * np.arctan(MU)
    d = np.cos(a) * N + np.sin(a) * w  # inside the round cone, towards more torque
    assert torque_share(d)[0] > 0.48
    assert inside(d[None], N[None], 0.0, np.arctan(MU))[0]  # the round widening admits it
    assert not inside(d[None], rays, 0.0, 0.0)[0]  # the exact cone does not
    assert float(angle_to_cone(d[None], rays)[0]) > 0.1  # by more than 5.7 deg
    # nor within a force-angle uncertainty of 0.1 rad, which the round cone's regions would widen further
    assert not inside(d[None], rays, 0.1, 0.0)[0]


def test_without_a_turn_the_exact_rays_lie_on_the_round_cone():
    """Translations only (x, y): ``N . T = 0`` and ``|T| = 1``, so the rays are the round cone's own edges."""
    c = dataclasses.replace(corner_on_floor(), dofs=("x", "y"), scales=np.ones(2))
    rays = friction_rays_at([c], np.zeros(2), MU)
    N = c.normal_at(np.zeros(2))
    ang = np.arccos(rays @ N / np.linalg.norm(rays, axis=1))
    assert np.allclose(ang, np.arctan(MU))


def test_two_tangents_that_act_give_rays_round_an_ellipse():
    T = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.5, 0.0]])
    rays = contact_rays(np.array([0.0, 1.0, 0.0, 0.0]), T, MU)
    off = rays - np.array([0.0, 1.0, 0.0, 0.0])
    assert len(rays) == 8
    assert np.allclose((off[:, 0] / MU) ** 2 + (off[:, 2] / (0.5 * MU)) ** 2, 1.0)


def test_extreme_rays_at_the_friction_rays_tolerance_keep_the_cone():
    rng = np.random.default_rng(3)
    G = rng.normal(size=(12, 3)) + np.array([0.0, 0.0, 3.0])
    G /= np.linalg.norm(G, axis=1, keepdims=True)
    E = extreme_rays_by_nnls(G, EXTREME_TOL)
    assert len(E) < len(G)
    d = rng.normal(size=(200, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    assert np.allclose(angle_to_cone_all(d, E), angle_to_cone_all(d, G), atol=1e-7)  # arccos near 0: 1e-8


@pytest.mark.slow  # one analysis of the turning block with friction, about 10 s
def test_a_turning_blocks_force_labels_come_from_the_exact_cones():
    """The block-in-a-corner fixture with friction 0.3: in an SP holding one corner (a vertical edge of the box) on the floor or the wall, directions that
    the round widening of its normals would label with that contact, the partition does not; and every
    direction it labels so lies within U_phi of the exact cone's rays over the SP."""
    from pfplan.pipeline import analyse
    from pfplan.spec import load_task

    fixture = Path(__file__).resolve().parent / "data" / "rotation" / "block_corner_rz.yaml"
    task = dataclasses.replace(load_task(str(fixture)), friction=0.3)
    an = analyse(task)
    part, cs = an.partition, an.cs
    D, u_phi, mu_angle = part.dirs.vectors, task.uncertainty.force_angle, np.arctan(task.friction)
    checked = 0
    for sp in part.sps:
        for h in sp.hypotheses:
            hyp = cs.hypotheses[h]
            if h == 0 or len(hyp.surfaces) != 1 or hyp.contacts[0].moving.kind == "face":
                continue
            rays = part.generators[sp.index][h]
            labelled = (part.force_labels[sp.index] >> h & 1).astype(bool)
            mask = part.sp_grid == sp.index
            q_sp = part.origin + np.argwhere(mask) * part.cell
            round_ = np.maximum(0.0, angle_to_cone_all(D, cs.normals_over(h, q_sp, part.cell)) - mu_angle) <= u_phi
            assert np.all(angle_to_cone_all(D[labelled], rays) <= u_phi + 1e-12)
            assert np.count_nonzero(round_ & ~labelled) > 0
            checked += 1
    assert checked > 0
