"""The friction damper's jam predicate against Whitney's quasi-static peg-in-hole analysis.

Whitney, "Quasi-static assembly of compliantly supported rigid parts", J. Dyn. Sys. Meas.
Control 104 (1982). A 2-D rectangular peg of width ``d = 2r`` in a hole of width ``D``,
clearance ratio ``c = (D - d)/D``, dofs ``x, y, rz``; the planner's predicate is
``pfplan.friction.sticks`` (the damper with friction gives ``v = 0``) on the contacts'
generalized normals (``pfplan.features.BasicContact.normal_at``) and friction tangents
(``pfplan.friction.contact_generators``, from ``geometry.point_jacobian``), scaled by a
``scale_length`` ``L`` that is not ``r``. The conditions below are derived by hand.

**Geometry.** World: the hole's walls are ``x = +-D/2`` below its entrance ``y = 0``; its
entrance corners are ``E_L = (-D/2, 0)`` and ``E_R = (D/2, 0)``. The peg's frame sits at
the middle of its tip, its axis ``+y``; ``q = (x, y, theta)``, ``theta > 0`` tilting the top
to the left. *Two-point contact* (Whitney's): contact 1, the peg's tip corner ``(r, 0)``
on the right wall (world normal ``n1 = (-1, 0)``, tangent ``t1 = (0, 1)``); contact 2, the
hole's corner ``E_L`` on the peg's left side at depth ``l`` along the peg's axis (normal
``n2 = (cos th, sin th)``, the side's inward normal; tangent ``t2 = (-sin th, cos th)``).
Closing the loop: ``x + r cos th = D/2`` and ``E_L = (x, y) + R(th)(-r, l)`` give
``D = d cos th + l sin th``, so ``l = (D - d cos th)/sin th ~ cD/theta`` (two-point contact
begins near depth ``cD/theta``).

**Statics.** Generalized force ``(F_x, F_y, M)``, ``M`` about the tip, counter-clockwise.
Since ``a x b`` is invariant under rotating both, the unit contact forces are, exactly,
``N1 = (-1, 0, r sin th)``, ``T1 = (0, 1, r cos th)``, ``N2 = (cos th, sin th, -l)``,
``T2 = (-sin th, cos th, -r)``: the normal force at the hole's corner has lever arm ``l``, the
friction along the peg's side lever arm ``r``. Whitney drops ``theta`` from the force
directions (not from ``l``): ``N1 = (-1, 0, 0)``, ``T1 = (0, 1, r)``, ``N2 = (1, 0, -l)``,
``T2 = (0, 1, -r)``. The applied force ``w = (F_x, -F_z, M)``, ``F_z > 0`` pushing in, is held
(the peg does not move: jammed, or wedged) when ``-w = l1 N1 + f1 T1 + l2 N2 + f2 T2`` with
``l1, l2 >= 0`` and ``|f_k| <= mu l_k``:

    F_x = l1 - l2,    F_z = f1 + f2,    M = l2 l + f2 r - f1 r.

With ``X = F_x/F_z``, ``Y = M/(r F_z)``, ``tau = l2/F_z`` and Whitney's ``lambda = l/(2 mu r)``,
``l1 = F_z (X + tau)``, ``f2 = F_z (1 + Y - 2 mu lambda tau)/2``, ``f1 = F_z (1 - Y + 2 mu lambda tau)/2``;
the four Coulomb bounds and ``tau >= 0``, ``tau >= -X`` are linear in ``tau``:

    tau >= (1 + Y) / (2 mu (1 + lambda)),          tau (lambda - 1) <= (1 + Y) / (2 mu),
    tau >= (Y - 1 - 2 mu X) / (2 mu (1 + lambda)), tau (lambda - 1) <= X - (1 - Y) / (2 mu).

* ``lambda > 1``: eliminating ``tau`` (every lower bound below every upper one) leaves, past
  redundant ones, three lines: the peg jams iff

      Y >= -1,    Y >= lambda - mu (1 + lambda) X,    Y >= 1 - 2 mu lambda X,

  a region bounded by the ray ``Y = -1`` from ``(1/mu, -1)`` (contact 1 alone on its friction
  cone), the line through ``(1/mu, -1)`` and ``(-1/mu, 1 + 2 lambda)`` (both contacts on their
  cones, friction up: Whitney's two-point jamming line), and from there the line of slope
  ``-2 mu lambda = -l/r`` (the moment of contact 2's normal force). These are the lines of
  Whitney's jamming diagram in his ``(F_x/F_z, M/(r F_z))`` plane, with his parameter
  ``lambda = l/(2 mu r)``, up to his sign conventions for ``F_x`` and ``M``.
* ``lambda < 1``: the ``tau`` bounds are all lower bounds, so every insertion force is held:
  the peg is **wedged** (``l < mu d``: the segment between the contacts lies inside both
  friction cones, as the angle it makes with ``n2`` is ``atan(l/d)``). With ``l ~ cD/theta`` and
  ``d ~ D`` that is ``theta > c/mu``: wedging is impossible when ``theta_0 < c/mu``.

**Exact in theta.** The held set is the cone of the four rays ``g_k+- = N_k +- mu T_k``; cut by
``F_z = 1`` it is the segment between the images of the rays whose friction points up,
``P1`` of ``g1+ = (-1, mu, r sin th + mu r cos th)`` and ``P2`` of
``g2+ = (cos th - mu sin th, sin th + mu cos th, -l - mu r)`` (in ``-w`` coordinates, a ray
``g`` maps to ``X = -g_x/g_y``, ``Y = -g_m/(r g_y)``), plus the directions of the combinations
of each contact's two rays with no ``F_z``: ``N1`` gives ``(1, -sin th)``, and
``cos th N2 - sin th T2 = (1, 0, r sin th - l cos th)`` gives ``(-1, (l cos th - r sin th)/r)``:

    P1 = (1/mu, -cos th - sin th/mu),
    P2 = (-(cos th - mu sin th)/(sin th + mu cos th), (l + mu r)/(r (sin th + mu cos th))),

and the peg is held iff ``Y`` lies above the line of slope ``-sin th`` through ``P1``, the line
``P1 P2``, and the line of slope ``-(l cos th - r sin th)/r`` through ``P2``. At ``theta -> 0``
these are the three lines above (``P1 -> (1/mu, -1)``, ``P2 -> (-1/mu, 1 + 2 lambda)``). The
first test compares the planner with these exact lines; another, at a tilt of 0.1 degree,
with Whitney's small-angle lines themselves.

The derivation takes the tilt within the friction angle, ``tan theta < mu`` (else contact 2's
friction pointing down still pushes the peg in, and the region gains a corner), as the
cases tested do. Whitney's ``lambda < 1`` statement counts the forces that load a contact:
one that loads neither (``N_k . delta >= 0`` for both, a moment untilting the peg) frees it in
the damper, since holding it would take a wedge's preload (:mod:`pfplan.friction`).

*One-point contact* (contact 1 only): ``F_x = l1``, ``F_z = f1``, ``-M = l1 r sin th + f1 r cos th``,
exactly: held iff ``M = -r (F_x sin th + F_z cos th)`` and ``|F_z| <= mu F_x``; any other
generalized force moves the peg (one contact cannot hold a moment off that plane).
"""

from __future__ import annotations

import numpy as np
import pytest

from pfplan.features import MOVING, BasicContact, Feature
from pfplan.friction import contact_generators, friction_damper, sticks

DOFS = ("x", "y", "rz")
HOLE = 0.010  #: D (m)


def _rot(th: float) -> np.ndarray:
    return np.array([[np.cos(th), -np.sin(th), 0.0], [np.sin(th), np.cos(th), 0.0], [0.0, 0.0, 1.0]])


class Peg:
    """The peg at tilt ``theta`` in one- or two-point contact, as the planner sees it."""

    def __init__(self, c: float, theta: float, two_point: bool = True, depth: float | None = None):
        self.D, self.r, self.theta = HOLE, (1.0 - c) * HOLE / 2, theta
        self.L = 3.0 * self.r  #: scale_length, on purpose not r
        self.scales = np.array([1.0, 1.0, self.L])
        d = 2 * self.r
        self.l = (self.D - d * np.cos(theta)) / np.sin(theta) if two_point else depth
        x = self.D / 2 - self.r * np.cos(theta)
        y = (self.r * np.sin(theta) - self.l * np.cos(theta))
        self.q = np.array([x, y, theta])
        z = np.zeros(3)
        corner = BasicContact(Feature(MOVING, "vertex", 0), Feature(1, "face", 0), DOFS, self.scales, "face-env",
                              np.array([self.r, 0.0, 0.0]), np.array([self.D / 2, 0.0, 0.0]), z,
                              np.array([-1.0, 0.0, 0.0]))
        side = BasicContact(Feature(MOVING, "face", 0), Feature(0, "vertex", 0), DOFS, self.scales, "face-moving",
                            np.array([-self.r, 0.0, 0.0]), np.array([-self.D / 2, 0.0, 0.0]),
                            np.array([-1.0, 0.0, 0.0]), z)
        self.contacts = [corner, side] if two_point else [corner]
        p1 = self.q[:2] + _rot(theta)[:2, :2] @ np.array([self.r, 0.0])
        world = [(np.r_[p1, 0.0], np.array([-1.0, 0, 0]), np.array([0, 1.0, 0]))]
        if two_point:
            world.append((np.array([-self.D / 2, 0, 0]), _rot(theta) @ np.array([1.0, 0, 0]),
                          _rot(theta) @ np.array([0, 1.0, 0])))
        gens = [contact_generators(DOFS, self.scales, self.q, p, n, t) for p, n, t in world]
        self.N = np.array([g[0] for g in gens])
        self.T = np.array([g[1] for g in gens])

    def direction(self, F_x: float, F_y: float, M: float) -> np.ndarray:
        """The commanded direction (scaled, unit) of an applied generalized force (N, N, N m)."""
        w = np.array([F_x, F_y, M]) / self.scales
        return w / np.linalg.norm(w)

    def held(self, F_x: float, F_y: float, M: float, mu: float) -> bool:
        return sticks(self.direction(F_x, F_y, M), self.N, mu, self.T)


def jam_lines(peg: Peg, mu: float) -> list[tuple[float, float, float]]:
    """The three lines bounding the two-point jamming region, exact in ``theta``, as
    ``(X0, Y0, slope)``: contact 1's face from ``P1``, the two-point line ``P1 P2``, contact 2's
    face from ``P2`` (module docstring)."""
    c, s, r, l = np.cos(peg.theta), np.sin(peg.theta), peg.r, peg.l
    X1, Y1 = 1 / mu, -c - s / mu
    X2, Y2 = -(c - mu * s) / (s + mu * c), (l + mu * r) / (r * (s + mu * c))
    return [(X1, Y1, -s), (X1, Y1, (Y2 - Y1) / (X2 - X1)), (X2, Y2, -(l * c - r * s) / r)]


def whitney_lines(mu: float, lam: float) -> list[tuple[float, float, float]]:
    """Whitney's small-angle lines: ``Y = -1``, ``Y = lam - mu (1 + lam) X``, ``Y = 1 - 2 mu lam X``."""
    return [(0.0, -1.0, 0.0), (0.0, lam, -mu * (1 + lam)), (0.0, 1.0, -2 * mu * lam)]


def jams(X: float, Y: float, lines) -> bool:
    """Two-point contact, ``F_z > 0``, ``lambda > 1``: held iff above all three lines."""
    return all(Y >= Y0 + m * (X - X0) for X0, Y0, m in lines)


def _margin(X: float, Y: float, lines) -> float:
    """How far (in Y) the point lies from the nearest line."""
    return min(abs(Y - Y0 - m * (X - X0)) for X0, Y0, m in lines)


def _depth_for(c: float, mu: float, lam: float) -> float:
    """The tilt at which two-point contact happens at Whitney's ``lambda``: ``l = 2 mu r lam``."""
    r, D = (1.0 - c) * HOLE / 2, HOLE
    l = 2 * mu * r * lam
    ths = np.linspace(1e-6, 0.5, 500001)
    gap = l * np.sin(ths) - (D - 2 * r * np.cos(ths))  # < 0 at theta = 0; its first root
    return float(ths[np.flatnonzero(gap >= 0)[0]])


def _sweep(peg: Peg, mu: float, lam: float, predicate, lines, margin: float = 0.02) -> tuple[int, int]:
    """(points compared, disagreements) over a grid of (X, Y) away from the lines."""
    compared = wrong = 0
    for X in np.linspace(-3 / mu, 3 / mu, 41):
        for Y in np.linspace(-5.0, 2 * lam + 5.0, 41):
            if _margin(X, Y, lines) < margin * (1 + abs(Y)):
                continue
            compared += 1
            wrong += predicate(X * 1.0, -1.0, Y * peg.r) != jams(X, Y, lines)
    return compared, wrong


CASES = [(c, mu, lam) for c in (0.002, 0.005, 0.01) for mu in (0.1, 0.3, 0.5) for lam in (2.0, 5.0)]


@pytest.mark.parametrize("c,mu,lam", CASES)
def test_two_point_jamming_agrees_with_whitney(c, mu, lam):
    peg = Peg(c, _depth_for(c, mu, lam))
    assert peg.l == pytest.approx(2 * mu * peg.r * lam, rel=1e-3)
    for k, bc in enumerate(peg.contacts):  # the planner's own normals, at a true contact
        assert abs(bc.g(peg.q)) < 1e-12
        assert np.allclose(bc.normal_at(peg.q), peg.N[k], atol=1e-12)
    assert np.tan(peg.theta) < mu  # the derivation's premise: the tilt within the friction angle
    lines = jam_lines(peg, mu)
    assert lines[0][2] > lines[1][2] > lines[2][2]  # a convex corner: the region above all three
    compared, wrong = _sweep(peg, mu, lam, lambda fx, fy, m: peg.held(fx, fy, m, mu), lines)
    assert compared > 500 and wrong == 0, f"{wrong} of {compared} forces disagree with the statics"


@pytest.mark.parametrize("mu", [0.1, 0.3, 0.5])
def test_at_a_small_tilt_jamming_agrees_with_whitneys_small_angle_lines(mu):
    """Whitney's lines themselves, where his small-angle statics hold: theta = 0.1 deg (c = 0.001,
    depth l ~ cD/theta), away from the lines by more than the terms he drops (X sin theta)."""
    c, lam = 0.001, None
    peg = Peg(c, np.radians(0.1))
    lam = peg.l / (2 * mu * peg.r)
    assert lam > 1
    lines = whitney_lines(mu, lam)
    compared, wrong = _sweep(peg, mu, lam, lambda fx, fy, m: peg.held(fx, fy, m, mu), lines, margin=0.05)
    assert compared > 500 and wrong == 0, f"{wrong} of {compared} forces disagree with Whitney's lines"


@pytest.mark.parametrize("c,mu,lam", CASES[::5])
def test_the_whitney_comparison_can_fail(c, mu, lam):
    """The sweep tells a predicate without friction, or with the wrong lever arm, from the right one."""
    peg = Peg(c, _depth_for(c, mu, lam))
    lines = jam_lines(peg, mu)
    frictionless = _sweep(peg, mu, lam, lambda fx, fy, m: peg.held(fx, fy, m, 0.0), lines)
    assert frictionless[1] > 0.2 * frictionless[0]
    short = Peg(c, peg.theta)
    short.N[1], short.T[1] = contact_generators(DOFS, short.scales, short.q,  # contact 2 put at depth l/2
                                                np.r_[short.q[:2] + _rot(peg.theta)[:2, :2] @ [-short.r, short.l / 2],
                                                      0.0], _rot(peg.theta) @ [1.0, 0, 0], _rot(peg.theta) @ [0, 1.0, 0])
    lever = _sweep(peg, mu, lam, lambda fx, fy, m: short.held(fx, fy, m, mu), lines)
    assert lever[1] > 0.02 * lever[0]


@pytest.mark.parametrize("c", [0.005, 0.01, 0.02])
@pytest.mark.parametrize("mu", [0.1, 0.3, 0.5])
def test_wedging_is_impossible_below_c_over_mu(c, mu):
    """Held against every insertion force that loads a contact exactly when ``l < mu d``; never
    for ``theta < c/mu``. (A force that loads neither contact, such as a moment untilting the
    peg, frees it: a wedge's internal forces need a preload the rigid model does not have.)"""
    rng = np.random.default_rng(0)
    forces = [(fx, -1.0, m) for fx, m in rng.uniform(-1, 1, size=(300, 2)) * [1 / mu, 4 * (1 - c) * HOLE / 2]]
    for theta in np.linspace(0.2, 3.0, 8) * c / mu:
        peg = Peg(c, theta)
        loading = [f for f in forces if np.any(peg.N @ peg.direction(*f) < 0)]
        assert len(loading) > 200
        wedged = all(peg.held(*f, mu) for f in loading)
        assert wedged == (peg.l < mu * 2 * peg.r), (theta, peg.l, mu * 2 * peg.r)
        if theta < c / mu:
            assert not wedged


@pytest.mark.parametrize("mu", [0.1, 0.3, 0.5])
def test_one_point_contact_holds_only_inside_its_friction_fan(mu):
    peg = Peg(0.01, 0.02, two_point=False, depth=0.004)
    r, th = peg.r, peg.theta
    for X in np.linspace(-2 / mu, 3 / mu, 26):
        if abs(abs(X) - 1 / mu) < 0.05 / mu:
            continue
        F_x, F_z = X, 1.0
        M = -r * (F_x * np.sin(th) + F_z * np.cos(th))  # on the plane of the fan
        assert peg.held(F_x, -F_z, M, mu) == (abs(F_z) <= mu * F_x), X
        for dm in (-0.1, 0.1):  # off it: never held
            assert not peg.held(F_x, -F_z, M + dm * r * F_z, mu)
    # pushed in along the wall with too little lateral force: the corner slides down it
    v, _, active = friction_damper(peg.direction(0.5 / mu, -1.0, -r * (0.5 / mu * np.sin(th) + np.cos(th))),
                                   peg.N, mu, peg.T)
    assert active == (0,) and v[1] < 0 and abs(peg.N[0] @ v) < 1e-9
