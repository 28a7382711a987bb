"""SP labels with rotational dofs (DESIGN.md §3, §11): ``h in P(q_hat)`` from curved constraints.

With a rotation among the dofs a basic contact's constraint ``g_k(q) = n_F(q) . (p_v(q) - p_F(q))``
(m; :meth:`pfplan.features.BasicContact.g`) is no longer affine, so the polyhedral pieces of
:mod:`pfplan.on_demand.labelling` do not exist. ``C_h`` is the same set,
``{g_k = 0 (k in h)}`` where the part's other separating axes do not separate and the other parts'
C-obstacles are not entered (:meth:`CurvedModel._choices`: with rotation a face of the environment
carries one contact per vertex of the moving part, and its separation is the least of their ``g``), and the box ``q_hat ± U`` meets
it when the least box norm ``s = min max_i |q_i - q_hat_i| / U_i`` over ``C_h`` is at most 1:

1. **reject** when some ``k in h`` has ``|g_k(q_hat)| > |grad g_k(q_hat)| . U + CURVE`` (the box
   cannot reach ``g_k = 0``; ``CURVE`` bounds the second-order term of a turn by ``U``);
2. solve the box-norm LP of the constraints linearised around the current point, project
   its solution onto the exact ``g_k = 0`` by Gauss–Newton, relinearise there, and repeat
   (sequential LP; with one equality its optimum is analytic, ``z = -b sign(a) / |a|_1``, unless
   it breaks an inequality): a projected point inside the box accepts (a certificate on the exact ``g``);
   an LP optimum above 1 once the iterates have settled rejects, and so does a first LP (linearised
   at ``q_hat``) above 1 by more than the linearisation's error bound (``CURVE / |grad g . U|``).

Every accepting configuration is checked with the collision oracle (FCL): pushed a little off the
surfaces along their generalized normals it must be free, pushed into one of them it must collide
with that surface's part. A configuration FCL contradicts is counted (:attr:`CurvedModel.fcl_disagreements`)
and does not accept.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations, product

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import cKDTree

from pfplan.on_demand.discovery import Contact, Discovery

#: the pieces' bound: the domain widened by this many U (as :mod:`pfplan.on_demand.labelling`)
BOUND = 4.0
#: slack (m) of the exact inequality checks
TOL = 1e-10
#: sequential-LP iterations at most
ITERATIONS = 4
#: Gauss-Newton steps at most, and the residual (m) they stop at
NEWTON_STEPS = 12
NEWTON_TOL = 1e-12
#: (in U, box norm) a box this far from every sample of a surface is not asked about it
NEAR = 1.5


@dataclass(frozen=True)
class CurvedHypothesis:
    """A contact hypothesis on curved constraints: its surfaces (indices into the model's ``surfaces``)."""

    surfaces: tuple[int, ...]
    keys: tuple  #: the surfaces' contact keys
    points: np.ndarray  #: (k, n) configurations of ``C_h`` found (samples, or Gauss-Newton points)
    middle: np.ndarray  #: (n,) the mean of its points inside the domain
    pieces: tuple = ()  #: none: the interface of :class:`pfplan.on_demand.labelling.HypothesisModel`


def gradient(contact, q: np.ndarray, U: np.ndarray) -> np.ndarray:
    """(n,) ``dg/dq`` at ``q`` (m per dof unit) by central differences of step 1e-6 U."""
    out = np.empty(len(q))
    for i in range(len(q)):
        e = np.zeros(len(q))
        e[i] = 1e-6 * U[i]
        out[i] = (contact.g(q + e) - contact.g(q - e)) / (2 * e[i])
    return out


def newton(contacts, q0: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, bool]:
    """Gauss-Newton onto ``{g_k(q) = 0}``: least steps in units of U from ``q0``; (q, converged)."""
    q = np.asarray(q0, dtype=float).copy()
    for _ in range(NEWTON_STEPS):
        r = np.array([c.g(q) for c in contacts])
        if np.max(np.abs(r)) < NEWTON_TOL:
            return q, True
        J = np.stack([gradient(c, q, U) for c in contacts]) * U  # in z = q / U
        dz, *_ = np.linalg.lstsq(J, -r, rcond=None)
        q = q + U * dz
    r = np.array([c.g(q) for c in contacts])
    return q, bool(np.max(np.abs(r)) < NEWTON_TOL)


class CurvedModel:
    """The hypotheses of what discovery found, on curved constraints, and the label queries on them.

    Parameters
    ----------
    discovery : the contacts found so far (the model rebuilds when it finds more).
    domain : (n, 2) the box whose C-surfaces make hypotheses (the workspace widened by 1.5 U).
    oracle : the collision queries that verify an accepting configuration.
    radius : (m) the moving part's bounding radius (bounds the second-order term of a turn).
    """

    def __init__(self, discovery: Discovery, domain: np.ndarray, oracle, radius: float):
        self.discovery = discovery
        self.domain = np.asarray(domain, dtype=float)
        self.U = discovery.U
        self.oracle = oracle
        rot = np.array([d in ("rx", "ry", "rz") for d in discovery.task.dofs])
        #: (m) bound on ``|g(q) - g(q_hat) - grad . (q - q_hat)|`` over a box ``± 2 U``
        self.curve = 0.5 * radius * (2.0 * float(np.sum(self.U[rot]))) ** 2 * 2.0
        self.margin = 0.0  #: the last LP's linearisation error bound (box norm)
        self.lp_solves = 0  #: LPs solved so far
        self.newton_runs = 0  #: Gauss-Newton projections run
        self.fcl_checks = 0  #: accepting configurations checked with FCL
        self.fcl_disagreements = 0  #: of those, contradicted by FCL
        self._built = None
        self.surfaces: list[Contact] = []
        self.hypotheses: list[CurvedHypothesis] = []
        self.order: list[int] = []

    # ---------------------------------------------------------------- building

    def _inside(self, q: np.ndarray, widen: float = 0.0) -> bool:
        lo, hi = self.domain[:, 0] - widen * self.U, self.domain[:, 1] + widen * self.U
        return bool(np.all(q >= lo) and np.all(q <= hi))

    def _axis(self, j: int) -> tuple:
        """The separating axis a contact's ``g`` measures along: the environment's face, the moving
        part's face, or the edge pair (several contacts of one axis: the vertices of a turning face)."""
        c = self.surfaces[j]
        if c.contact.kind == "face-env":
            return (c.part, "env", c.key[2])
        if c.contact.kind == "face-moving":
            return (c.part, "moving", c.key[1])
        return (c.part, "edges", c.key[1], c.key[2])

    def _choices(self, members: tuple[int, ...], q_hat: np.ndarray | None = None) -> list[tuple[tuple, tuple]]:
        """``C_h`` as a union over choices ``(le, ge)``: contacts held at ``g <= 0`` and at ``g >= 0``.

        A part's C-obstacle is where every axis's separation ``G_a = min g (contacts of a)`` is
        negative. On ``C_h``: the other contacts of the members' axes are at ``g >= 0``; every other
        axis of the members' parts has some contact at ``g <= 0``; every other part has some axis
        with all its contacts at ``g >= 0``. With ``q_hat``, choices the box cannot satisfy are
        dropped (a contact's bound over the box decides it)."""
        every = self.surfaces
        axes: dict[tuple, list[int]] = {}
        for j in range(len(every)):
            axes.setdefault(self._axis(j), []).append(j)
        mine_axes = {self._axis(k) for k in members}
        mine_parts = {every[k].part for k in members}
        ge_fixed = tuple(j for a in mine_axes for j in axes[a] if j not in members)

        def could(j, sign):  # whether sign * g_j >= 0 somewhere in the box
            if q_hat is None:
                return True
            c = every[j].contact
            a = gradient(c, q_hat, self.U)
            return sign * c.g(q_hat) + np.abs(a) @ self.U + self.curve >= 0

        groups = []  # each: list of (le, ge) alternatives
        for a, js in axes.items():
            if a[0] in mine_parts and a not in mine_axes:
                groups.append([((j,), ()) for j in js if could(j, -1.0)])
        for part in sorted({c.part for c in every} - mine_parts):
            alts = []
            for a, js in axes.items():
                if a[0] == part and all(could(j, 1.0) for j in js):
                    if q_hat is not None and all(could(j, 1.0) and not could(j, -1.0) for j in js):
                        alts = [((), ())]  # this axis separates the whole box from the part
                        break
                    alts.append(((), tuple(js)))
            groups.append(alts)
        out = []
        for pick in product(*groups):
            le = tuple(j for p in pick for j in p[0])
            ge = ge_fixed + tuple(j for p in pick for j in p[1])
            out.append((le, ge))
        return out

    def _holds(self, q: np.ndarray, choice) -> bool:
        tol = TOL + 1e-9 * float(np.max(self.U))
        le, ge = choice
        return (all(self.surfaces[j].contact.g(q) <= tol for j in le)
                and all(self.surfaces[j].contact.g(q) >= -tol for j in ge))

    def _exact_ok(self, q: np.ndarray, members: tuple[int, ...]) -> bool:
        """Whether ``q`` (on the members' surfaces) satisfies one of ``C_h``'s choices exactly."""
        return any(self._holds(q, ch) for ch in self._choices(members))

    def _verified(self, q: np.ndarray, members: tuple[int, ...]) -> bool:
        """FCL at ``q``: free just off every surface it touches, colliding just into the first member's part."""
        self.fcl_checks += 1
        every = self.surfaces
        active = [j for j, c in enumerate(every) if abs(c.contact.g(q)) < 1e-9]  # touching here: members and others at g = 0
        n = np.sum([every[k].contact.normal_at(q) for k in set(members) | set(active)], axis=0)
        n = n / self.discovery.scales
        n /= max(np.linalg.norm(n / self.U), 1e-300)
        eps = 1e-4
        k0 = members[0]
        n0 = every[k0].contact.normal_at(q) / self.discovery.scales
        n0 /= max(np.linalg.norm(n0 / self.U), 1e-300)
        off = not bool(self.oracle.colliding_many((q + eps * n)[None])[0])
        into = bool(self.oracle.colliding_many((q - eps * n0)[None], every[k0].part)[0])
        if off and into:
            return True
        self.fcl_disagreements += 1
        return False

    def refresh(self) -> bool:
        """Rebuild the hypotheses if discovery found more since; whether it did."""
        stamp = self.discovery.version
        if stamp == self._built:
            return False
        self._built = stamp
        every = self.discovery.surfaces()
        self.surfaces = every
        U = self.U
        keep = []
        for k, c in enumerate(every):
            pts = np.asarray(c.samples)
            inside = pts[np.all((pts >= self.domain[:, 0]) & (pts <= self.domain[:, 1]), axis=1)]
            if len(inside):
                keep.append((c.part, *inside.mean(axis=0), k))
        keep.sort()
        order = [int(t[-1]) for t in keep]
        hyps = []
        for k in order:
            pts = np.asarray(every[k].samples)
            inside = pts[np.all((pts >= self.domain[:, 0]) & (pts <= self.domain[:, 1]), axis=1)]
            hyps.append(CurvedHypothesis((k,), (every[k].key,), pts, inside.mean(axis=0)))

        def formation(members: tuple[int, ...], seeds: np.ndarray) -> CurvedHypothesis | None:
            cons = [every[m].contact for m in members]
            found = []
            for s in seeds:
                self.newton_runs += 1
                q, ok = newton(cons, s, U)
                if ok and self._inside(q, BOUND) and self._exact_ok(q, members):
                    found.append(q)
            if not found:
                return None
            pts = np.unique(np.round(np.asarray(found), 12), axis=0)
            inside = pts[np.all((pts >= self.domain[:, 0]) & (pts <= self.domain[:, 1]), axis=1)]
            if not len(inside) or not self._verified(inside[0], members):
                return None
            return CurvedHypothesis(members, tuple(every[m].key for m in members), pts, inside.mean(axis=0))

        def seeds_of(points: np.ndarray, other: np.ndarray, most: int = 48) -> np.ndarray:
            """Points of one set nearest the other (in U), at most ``most``."""
            d = np.min(np.max(np.abs(points[:, None] - other[None]) / U, axis=2), axis=1)
            return points[np.argsort(d)[:most]]

        pairs = {}
        for i, j in combinations(range(len(order)), 2):
            ki, kj = order[i], order[j]
            pi, pj = np.asarray(every[ki].samples), np.asarray(every[kj].samples)
            h = formation((ki, kj), seeds_of(pi, pj))
            if h is not None:
                pairs[(i, j)] = h
                hyps.append(h)
        if len(U) >= 3:
            for i, j, k in combinations(range(len(order)), 3):
                if not all(p in pairs for p in ((i, j), (i, k), (j, k))):
                    continue
                members = (order[i], order[j], order[k])
                h = formation(members, seeds_of(pairs[(i, j)].points, pairs[(i, k)].points, 12))
                if h is not None:
                    hyps.append(h)
        self.order = order
        self.hypotheses = hyps
        return True

    # ---------------------------------------------------------------- queries

    def _lp(self, q_hat: np.ndarray, q0: np.ndarray, members, pick) -> tuple[float, np.ndarray | None]:
        """The box-norm LP of the constraints linearised at ``q0``: (s, q) or (inf, None)."""
        every = self.surfaces
        U, n = self.U, len(q_hat)
        mine = {every[k].part for k in members}
        eq, ub = [], []  # rows (a, b) of a . z + b (= | <=) 0, z = (q - q_hat) / U

        def row(j, sign):
            c = every[j].contact
            a = gradient(c, q0, U)
            b = c.g(q0) + a @ (q_hat - q0)
            a = a * U
            nrm = max(np.linalg.norm(a), 1e-300)
            return sign * a / nrm, sign * b / nrm

        for k in members:
            eq.append(row(k, 1.0))
        g_scale = min(max(np.linalg.norm(gradient(every[k].contact, q0, U) * U), 1e-300) for k in members)
        self.margin = self.curve / g_scale  # the linearisation's error bound, in box norm
        le, ge = pick
        for j in le:
            ub.append(row(j, 1.0))
        for j in ge:
            ub.append(row(j, -1.0))
        if len(eq) == 1:  # one equality: the box-norm optimum is analytic; the LP only if it breaks a row
            a, b = eq[0]
            z = -b / np.sum(np.abs(a)) * np.sign(a)
            if all(r @ z + c <= 1e-12 for r, c in ub):
                return float(np.max(np.abs(z))), q_hat + U * z
        box = np.vstack([np.c_[np.eye(n), -np.ones(n)], np.c_[-np.eye(n), -np.ones(n)]])
        A_ub = np.vstack([box] + [np.r_[a, 0.0][None] for a, _ in ub])
        b_ub = np.r_[np.zeros(2 * n), [-b for _, b in ub]]
        A_eq = np.vstack([np.r_[a, 0.0][None] for a, _ in eq])
        b_eq = np.array([-b for _, b in eq])
        self.lp_solves += 1
        res = linprog(np.r_[np.zeros(n), 1.0], A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq,
                      bounds=[(None, None)] * n + [(0, None)], method="highs")
        if res.status != 0:
            return np.inf, None
        return float(res.fun), q_hat + U * res.x[:n]

    def _box_norm(self, q: np.ndarray, q_hat: np.ndarray) -> float:
        return float(np.max(np.abs(q - q_hat) / self.U))

    def box_distance(self, q_hat: np.ndarray, h: int, stop_at: float | None = None) -> float:
        """The least ``s`` such that the box ``q_hat ± s U`` meets hypothesis ``h`` (by sequential
        LP and Gauss-Newton; exact at a certificate: a verified point of ``C_h`` at box norm ``s``).
        With ``stop_at`` it returns as soon as a certificate at most that is found, or the LP says
        more (then its value is a bound, not the distance)."""
        q_hat = np.asarray(q_hat, dtype=float)
        hyp = self.hypotheses[h]
        members = hyp.surfaces
        cons = [self.surfaces[k].contact for k in members]
        best = np.inf
        for pick in self._choices(members, q_hat):
            q0 = q_hat.copy()
            prev = None
            for _ in range(ITERATIONS):
                s_lp, q_lp = self._lp(q_hat, q0, members, pick)
                if q_lp is None:
                    break
                self.newton_runs += 1
                q, ok = newton(cons, q_lp, self.U)
                if ok and self._holds(q, pick):
                    s = self._box_norm(q, q_hat)
                    if s < best and self._verified(q, members):
                        best = s
                    if stop_at is not None and best <= stop_at:
                        return best
                if stop_at is not None and prev is None and s_lp > stop_at + self.margin:
                    break  # linearised at q_hat, and above by more than its error: cannot meet the box
                if stop_at is not None and s_lp > stop_at + 1e-9 and prev is not None and abs(s_lp - prev) < 1e-6:
                    break  # settled above: this choice cannot meet the box
                if prev is not None and abs(s_lp - prev) < 1e-9:
                    break
                prev = s_lp
                q0 = q if ok else q_lp
        return best

    def meets(self, q_hat: np.ndarray, h: int) -> bool:
        """Whether the box ``q_hat ± U`` meets hypothesis ``h`` (the steps of the module docstring)."""
        q_hat = np.asarray(q_hat, dtype=float)
        members = self.hypotheses[h].surfaces
        cons = [self.surfaces[k].contact for k in members]
        for c in cons:
            a = gradient(c, q_hat, self.U)
            if abs(c.g(q_hat)) > np.abs(a) @ self.U + self.curve:
                return False
        return self.box_distance(q_hat, h, stop_at=1.0) <= 1.0

    def labels(self, Q: np.ndarray) -> np.ndarray:
        """(k, H) bool: whether the box ``Q[i] ± U`` meets each hypothesis."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        out = np.zeros((len(Q), len(self.hypotheses)), dtype=bool)
        single = {hyp.surfaces[0]: h for h, hyp in enumerate(self.hypotheses) if len(hyp.surfaces) == 1}
        for h, hyp in enumerate(self.hypotheses):
            if len(hyp.surfaces) == 1:
                # a box farther than NEAR U from every sample cannot meet the surface (discovery's
                # samples lie within a lattice step of every point of it, the step is under U / 2)
                d, _ = cKDTree(hyp.points / self.U).query(Q / self.U, p=np.inf, distance_upper_bound=NEAR)
                rows = np.flatnonzero(d <= NEAR)
            else:  # a formation's set lies in each of its surfaces'
                rows = np.flatnonzero(np.all(out[:, [single[k] for k in hyp.surfaces]], axis=1))
            for i in rows:
                out[i, h] = self.meets(Q[i], h)
        return out
