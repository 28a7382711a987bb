"""The hybrid force ceiling: a velocity-controlled translation yields to a reading past ``control.force_limit``
(issue 8; DESIGN.md §6).

A hybrid spec regulates the force along its basis and controls the velocity along the rest. Off the basis the
servo drives the part at the commanded speed whatever it meets, so a contact the state does not model, met along a
velocity-controlled translation, is pushed until the servo's lead bound (``Kp`` times
:data:`controllers.base.VELOCITY_LEAD`, 50 N): on peg-rz-003 of the rotating family of seed 3 (hybrid trial 2) the
held ``efghEF``'s run-time spec moved the peg along the floor's normal, the readings (2.2, 11 -> 54) N fitted no
state, and the compliant peg sank through the floor until the measured pose left the workspace.

The rule (:class:`ForceCeiling`): at each decision the reading's part off the spec's force basis,
``P⊥ f̂ = (I - BᵀB) f̂``, is taken over the translations that do not yield to the reading already (every one of a
plan's :class:`~pfplan.plan_model.HybridSpec`; the ``held`` ones of an
:class:`~pfplan.plan_model.AccommodatingHybridSpec`); when its norm exceeds the task's ``control.force_limit`` the
spec is replaced, for the rest of the hold of that state, by the same spec whose translations off the basis yield to
the reading at the damping law's admittance ``A`` (``v += A P⊥ f̂``): along an unmodelled contact's normal the
motion then stops where ``s (δ·n) + A f·n = 0``, a push of at most ``s/A`` (5 N at the shipped gains), and the part
slides along it as under the damping law. The force-controlled rows, the velocity command and the turns held past the
goal's turn range are unchanged. Entering another state takes the plan's (or run-time) spec back; the ceiling is
asked afresh there. A run whose readings never pass the limit gets the very specs it got without the rule.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from pfplan.bases import orthonormal_basis
from pfplan.plan_model import AccommodatingHybridSpec, HybridSpec


def off_basis(spec: HybridSpec, rotational) -> np.ndarray:
    """(k, n): the rows of ``I - BᵀB`` (``B`` ``spec``'s force basis made orthonormal) of the translations whose
    motion does not yield to the reading (module docstring): ``|M f̂|`` is the reading those rows push against."""
    stiff = ~np.asarray(rotational, dtype=bool)
    n = len(stiff)
    B = orthonormal_basis(spec.force_basis, n)
    P = np.eye(n) - (B.T @ B if len(B) else 0.0)
    if isinstance(spec, AccommodatingHybridSpec) and spec.admittance > 0:
        held = np.zeros(n, bool)
        held[list(spec.held)] = True
        stiff &= held
    return P[stiff]


def excess(spec: HybridSpec, f_hat: np.ndarray, rotational) -> float:
    """The norm of the reading ``f_hat`` (scaled, N) off ``spec``'s force basis over the translations whose motion
    does not yield to it (:func:`off_basis`)."""
    return float(np.linalg.norm(off_basis(spec, rotational) @ np.asarray(f_hat, dtype=float)))


def yielding(spec: HybridSpec, admittance: float, rotational) -> AccommodatingHybridSpec:
    """``spec`` with its translations off the force basis yielding to the reading at ``admittance`` (m/s/N); the turns
    an accommodating spec holds stay held, the turns of a plan's spec too (they did not yield before)."""
    rot = np.asarray(rotational, dtype=bool)
    if isinstance(spec, AccommodatingHybridSpec):
        held = tuple(i for i in spec.held if rot[i])
        return replace(spec, admittance=float(spec.admittance or admittance), held=held)
    held = tuple(int(i) for i in np.flatnonzero(rot))
    return AccommodatingHybridSpec(force_basis=spec.force_basis, force=spec.force,
                                   velocity_direction=spec.velocity_direction, speed=spec.speed,
                                   admittance=float(admittance), held=held)


class ForceCeiling:
    """The ceiling of one hybrid run (mutable: one per executor, fed every decision).

    >>> from types import SimpleNamespace as NS
    >>> c = ForceCeiling(NS(force_limit=10.0, admittance=0.006), rotational=(False, False))
    >>> spec = HybridSpec(force_basis=((1.0, 0.0),), force=2.0, velocity_direction=(0.0, -1.0), speed=0.03)
    >>> c.spec(spec, np.array([30.0, 4.0])) is spec  # 30 N along the force row, 4 N off it
    True
    >>> y = c.spec(spec, np.array([3.0, 12.0]))  # 12 N along the velocity-controlled row: yield
    >>> (type(y).__name__, y.admittance, y.held, c.on)
    ('AccommodatingHybridSpec', 0.006, (), True)
    >>> c.spec(spec, np.array([0.0, 0.0])) == y  # for the rest of the hold
    True
    >>> c.reset(); c.spec(spec, np.array([0.0, 0.0])) is spec
    True
    """

    def __init__(self, control, rotational):
        self.limit = float(control.force_limit)
        self.admittance = float(control.admittance)
        self.rotational = np.asarray(rotational, dtype=bool)
        self.on = False  #: whether the held state's motion yields (since the reading passed the limit)
        self.times = 0  #: how often the limit was passed in the run (for traces)
        self._made: dict[HybridSpec, AccommodatingHybridSpec] = {}
        self._last = None  #: the last spec a decision gave (the one a decision without a spec keeps)
        self._rows: dict[int, tuple] = {}  #: id(spec) -> (spec, its off_basis rows): the specs are the executor's, kept

    def reset(self) -> None:
        """A new state is held: its spec as it is until a reading passes the limit."""
        self.on = False

    def capped(self, decided, f_hat: np.ndarray):
        """The executor's decision, spec ``decided`` (None: the last one goes on): the spec to send instead
        (:meth:`spec` of the spec in force), or None when the spec in force stands (or is no hybrid spec)."""
        if decided is not None:
            self._last = decided
        if not isinstance(self._last, HybridSpec):
            return None
        applied = self.spec(self._last, f_hat)
        return None if applied is self._last else applied

    def spec(self, spec: HybridSpec, f_hat: np.ndarray) -> HybridSpec:
        """The spec to apply now: ``spec``, or once a reading of this hold has passed the limit its yielding form
        (:func:`yielding`, made once per spec)."""
        if not self.on:
            kept = self._rows.get(id(spec))
            if kept is None or kept[0] is not spec:
                kept = self._rows[id(spec)] = (spec, off_basis(spec, self.rotational))
            if float(np.linalg.norm(kept[1] @ np.asarray(f_hat, dtype=float))) > self.limit:
                self.on = True
                self.times += 1
        if not self.on:
            return spec
        made = self._made.get(spec)
        if made is None:
            made = self._made[spec] = yielding(spec, self.admittance, self.rotational)
        return made
