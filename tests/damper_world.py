"""A test double of the world for translational tasks: the part moving under the frictionless
generalized damper (DESIGN.md §4, :func:`pfplan.cones.damper`) against the true geometry.

Contacts are the task's C-surfaces (planes through their samples, translations only); FCL
decides where a motion meets a new surface and where a surface ends under the part (off a
convex edge). Observations are the true configuration off by a fixed offset within U, and
the damper's reaction read at a firm magnitude (``READING`` times U_M) when there is one.
"""

from __future__ import annotations

import copy

import numpy as np

from pfplan.cones import damper
from pfplan.fcl_scene import Scene

#: distance (m) the part is lifted off the surfaces it touches before FCL is asked about others
LIFT = 1e-7
#: distance (m) within which the part touches a surface
TOUCH = 1e-6
#: a force reading is this many times U_M
READING = 3.0


class DamperWorld:
    """The part of a translational task under damping control, at configuration ``q`` touching ``contacts``."""

    def __init__(self, an, q: np.ndarray, contacts=(), offset: np.ndarray | None = None,
                 scene: Scene | None = None):
        assert not any(an.task.rotational), "translations only: C-surfaces are planes"
        self.cs = an.cs
        self.scene = scene or Scene.from_task(an.task)
        self.force = READING * an.task.uncertainty.force_magnitude
        self.normals = np.array([s.normal for s in self.cs.surfaces])
        self.parts = [s.part for s in self.cs.surfaces]
        self.offsets = np.array([np.median(s.points @ s.normal) for s in self.cs.surfaces])
        self.convex = {frozenset(h.surfaces): h.convex for h in self.cs.hypotheses}
        self.q = np.asarray(q, float).copy()
        self.contacts = frozenset(contacts)
        self.offset = np.zeros(len(self.q)) if offset is None else np.asarray(offset, float)
        self.reaction = np.zeros(len(self.q))

    def motion(self, delta: np.ndarray, contacts=None) -> tuple[np.ndarray, np.ndarray]:
        """The damper motion and reaction (scaled) of ``delta`` at the current contacts (or ``contacts``)."""
        ks = sorted(self.contacts if contacts is None else contacts)
        N = self.normals[ks].reshape(-1, len(self.q))
        v, f, _ = damper(delta, N, self.convex.get(frozenset(ks), False))
        return v, f

    def observe(self) -> tuple[np.ndarray, np.ndarray]:
        """The measured configuration (dof units) and force (scaled, N) now."""
        mag = np.linalg.norm(self.reaction)
        f_hat = self.reaction / mag * self.force if mag > 1e-9 else np.zeros(len(self.q))
        return self.q + self.offset, f_hat

    def _colliding(self, q: np.ndarray, part: int | None = None) -> bool:
        return bool(self.scene.colliding_many(np.atleast_2d(q), part=part)[0])

    def _lifted(self, q: np.ndarray, contacts) -> np.ndarray:
        return q + LIFT * self.normals[sorted(contacts)].sum(axis=0) if contacts else q

    def _supported(self, q: np.ndarray, k: int) -> bool:
        """Whether surface ``k`` is under the part at ``q`` (pushed into it, the part meets its body)."""
        return self._colliding(q - 2 * LIFT * self.normals[k], part=self.parts[k])

    def touching(self, q: np.ndarray) -> frozenset:
        """The surfaces within ``TOUCH`` of ``q`` that are there (not only their planes)."""
        gap = np.abs(self.normals @ q - self.offsets)
        return frozenset(int(k) for k in np.flatnonzero(gap <= TOUCH) if self._supported(q, int(k)))

    def step(self, delta: np.ndarray, length: float) -> None:
        """Move along the damper motion of ``delta`` by at most ``length`` (m): up to a new
        surface met on the way, or to the end of a surface under the part (a convex edge),
        whichever comes first. Where the part cannot move at all, it takes on the surface
        right ahead, or leaves the surface that ends under it, and tries again."""
        contacts = self.contacts
        for _ in range(4):
            v, _ = self.motion(delta, contacts)
            kept = frozenset(k for k in contacts if abs(self.normals[k] @ v) <= 1e-9)  # slid along
            if np.linalg.norm(v) <= 1e-9:
                break
            start, end = self.q, self.q + length * v
            hit = self._colliding(self._lifted(end, kept))
            if hit:
                end = start + self._last(lambda x: not self._colliding(self._lifted(x, kept)), start, end)
            if not all(self._supported(end, k) for k in kept):
                end = start + self._last(lambda x: all(self._supported(x, k) for k in kept), start, end)
                hit = False
            if np.linalg.norm(end - start) > 1e-3 * TOUCH:
                self.q, contacts = end, self.touching(end) | kept
                break
            if hit:  # the surface right ahead, the nearest of those the motion approaches
                gap = np.abs(self.normals @ start - self.offsets)
                gap[[k for k in range(len(gap)) if k in contacts or self.normals[k] @ v >= 0]] = np.inf
                contacts = contacts | {int(np.argmin(gap))}
            else:  # at the end of a surface: leave it
                ahead = start + TOUCH * v / np.linalg.norm(v)
                contacts = frozenset(k for k in contacts if self._supported(ahead, k))
        self.contacts = contacts
        self.reaction = self.motion(delta)[1]  # quasi-static: the reaction of the contacts now held

    @staticmethod
    def _last(ok, start: np.ndarray, end: np.ndarray, iters: int = 40) -> np.ndarray:
        """The offset from ``start`` to the last point towards ``end`` where ``ok`` holds."""
        lo, hi = 0.0, 1.0
        for _ in range(iters):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if ok(start + mid * (end - start)) else (lo, mid)
        return lo * (end - start)


def start_in(an, s, delta: np.ndarray, rng: np.random.Generator, tries: int = 200) -> DamperWorld | None:
    """A world whose observation under ``delta`` classifies to state ``s``: a free true
    configuration below a cell of its SP (null states) or a contact-space sample of one of
    its hypotheses (force states), measured off by an offset drawn inside U."""
    cs, space, part = an.cs, an.space, an.partition
    cells = part.centres()[part.sp_grid.ravel() == s.sp]
    contacts = [h for h in s.hypotheses if h != 0]
    scene = Scene.from_task(an.task)
    for _ in range(tries):
        e = (2 * rng.random(an.task.n) - 1) * cs.U
        if s.null_force:
            w = DamperWorld(an, cells[rng.integers(len(cells))] - e, (), e, scene)
            if w.touching(w.q) or w._colliding(w.q):
                continue
        else:
            hyp = cs.hypotheses[contacts[rng.integers(len(contacts))]]
            w = DamperWorld(an, hyp.points[rng.integers(len(hyp.points))], hyp.surfaces, e, scene)
        w.reaction = w.motion(delta)[1]
        got = space.classify(*w.observe())
        if got is not None and got.name == s.name:
            return w
    return None


def first_transition(an, s, delta: np.ndarray, w: DamperWorld, step: float, max_steps: int = 3000):
    """Roll the world out under ``delta`` until its observation classifies to a state other
    than ``s`` (observations the space calls impossible are passed over); the last step is
    retaken in fiftieths, so no state between is skipped. Returns that state's name (``None``
    when none is met) and the contacts held just before it and at it."""
    for _ in range(max_steps):
        before = copy.copy(w)
        w.step(delta, step)
        got = an.space.classify(*w.observe())
        if got is None or got.name == s.name:
            continue
        w = before
        for _ in range(50):
            held = w.contacts
            w.step(delta, step / 50)
            got = an.space.classify(*w.observe())
            if got is not None and got.name != s.name:
                return got.name, held, w.contacts
    return None, w.contacts, w.contacts
