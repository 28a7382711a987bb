"""The plan model (DESIGN.md §9): a plan, its operators and their control specs, typed.

One set of frozen dataclasses for what a plan file holds: :mod:`pfplan.plan_io` writes
and reads them, the executor runs their operators, ``controllers/`` execute their specs.
A document read from disk is checked once, by :func:`plan_from_document`; what comes out
is well-formed. :meth:`Plan.to_document` gives the file's content back key for key, so a
plan read and written again is the same bytes.

Vectors are tuples of floats in scaled coordinates (DESIGN.md §2); angles in degrees.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Mapping

import numpy as np

from pfplan.spec import MODES

FORMAT = "pfplan.plan/1"
#: loop kinds the planner reports (:class:`pfplan.loops.Loop`)
LOOP_KINDS = ("repetitive", "pseudo")

Vector = tuple[float, ...]
Arc = tuple[float, float]


class MalformedPlan(ValueError):
    """What makes a plan document unusable, in one line that names the key."""


@dataclass(frozen=True)
class DampingSpec:
    """Damping control: move along ``direction`` at ``speed``, yielding to force by ``admittance``."""

    direction: Vector  #: unit motion direction (scaled)
    speed: float  #: m/s (scaled)
    admittance: float  #: (m/s)/N


@dataclass(frozen=True)
class StiffnessSpec:
    """Stiffness control: a setpoint advancing along ``direction``, at most ``lead`` ahead."""

    direction: Vector  #: unit motion direction (scaled)
    stiffness: float  #: N/m
    lead: float  #: m (scaled)


@dataclass(frozen=True)
class HybridSpec:
    """Hybrid control: regulate ``force`` along ``force_basis``, move along the rest."""

    force_basis: tuple[Vector, ...]  #: orthonormal rows (k, n), pointing out of the environment
    force: float  #: N along each basis vector
    velocity_direction: Vector  #: unit motion direction (scaled)
    speed: float  #: m/s (scaled)


@dataclass(frozen=True)
class AccommodatingHybridSpec(HybridSpec):
    """A run-time hybrid spec (six dofs, :mod:`pfplan.six_dof_hybrid`; rotating tasks of fewer dofs,
    :mod:`pfplan.rotating_hybrid`) whose motion subspace also yields to the reading: ``v += admittance * P⊥ f̂``
    off ``force_basis``. Never written to a plan file."""

    admittance: float = 0.0  #: m/s/N along the motion subspace (the damping law's A)
    held: tuple[int, ...] = ()  #: dofs that do not yield (turns measured past the goal's turn range)

    @classmethod
    def of_motion(cls, basis: np.ndarray, velocity: np.ndarray, control, held=()) -> "AccommodatingHybridSpec":
        """The spec of force rows ``basis`` (k, n) and velocity direction ``velocity`` (n,) with the task's
        ``control`` (its force, speed and admittance), not yielding along ``held``."""
        return cls(force_basis=tuple(tuple(float(x) for x in b) for b in basis), force=float(control.force),
                   velocity_direction=tuple(float(x) for x in velocity), speed=float(control.speed),
                   admittance=float(control.admittance), held=tuple(int(i) for i in held))


ModeSpec = DampingSpec | StiffnessSpec | HybridSpec
#: the spec class of each control mode
SPEC_TYPES: dict[str, type] = {"damping": DampingSpec, "stiffness": StiffnessSpec, "hybrid": HybridSpec}


@dataclass(frozen=True)
class ControlSpecs:
    """The spec of one operator in each control mode."""

    damping: DampingSpec
    stiffness: StiffnessSpec
    hybrid: HybridSpec

    def of(self, mode: str) -> ModeSpec:
        """The spec of ``mode`` (one of :data:`pfplan.spec.MODES`)."""
        return getattr(self, mode)

    @classmethod
    def from_dict(cls, specs: Mapping[str, Mapping[str, Any]]) -> "ControlSpecs":
        """From trusted data, e.g. :func:`pfplan.control_specs.specs_for`."""
        return cls(**{mode: _spec(SPEC_TYPES[mode], specs[mode]) for mode in MODES})

    def to_dict(self) -> dict:
        return {mode: _spec_dict(self.of(mode)) for mode in MODES}


@dataclass(frozen=True)
class PlanOperator:
    """An operator set: its directions, central direction and margin (and its specs)."""

    directions: tuple[Vector, ...]  #: the candidate directions of the set (unit, scaled)
    central: Vector  #: the direction applied
    margin_deg: float  #: angle from ``central`` to the nearest direction outside the set
    arcs_deg: tuple[Arc, ...] | None = None  #: 2 dof: the set as counter-clockwise arcs
    specs: ControlSpecs | None = None  #: how to apply it (None for the common operator)

    def to_dict(self) -> dict:
        doc: dict = {"directions": [list(v) for v in self.directions], "central": list(self.central),
                     "margin_deg": self.margin_deg}
        if self.arcs_deg is not None:
            doc["arcs_deg"] = [list(a) for a in self.arcs_deg]
        if self.specs is not None:
            doc["specs"] = self.specs.to_dict()
        return doc


@dataclass(frozen=True)
class PlanLoop:
    """A loop of SOLGraph (DESIGN.md §5.5)."""

    states: tuple[str, ...]  #: a witness closed walk
    kind: str  #: one of :data:`LOOP_KINDS`
    component: tuple[str, ...] = ()  #: every state of its component
    reason: str | None = None  #: why the planner could not avoid it (repetitive loops)

    def to_dict(self) -> dict:
        doc: dict = {"states": list(self.states), "kind": self.kind, "component": list(self.component)}
        if self.reason:
            doc["reason"] = self.reason
        return doc


@dataclass(frozen=True)
class PlanSurface:
    """A C-surface of the analysis (a letter of the state names)."""

    letter: str
    part: str  #: the environment part it belongs to
    normal: Vector  #: its generalized normal (scaled)
    samples: int  #: sampled configurations on it


@dataclass(frozen=True)
class PlanFormation:
    """A formation: two or more C-surfaces met together."""

    name: str
    surfaces: tuple[str, ...]  #: their letters
    kind: str  #: ``convex`` or ``concave``
    point: Vector  #: a sampled configuration of it (dof units)


@dataclass(frozen=True)
class PlanState:
    """A PF-state of the partition."""

    name: str
    sp: str  #: the name of its SP (``O`` for free space alone)
    hypotheses: tuple[str, ...]
    null_force: bool
    goal: bool
    force_arcs_deg: tuple[Arc, ...] | None = None  #: 2 dof force states: their force region

    def to_dict(self) -> dict:
        doc: dict = {"name": self.name, "sp": self.sp, "hypotheses": list(self.hypotheses),
                     "null_force": self.null_force, "goal": self.goal}
        if self.force_arcs_deg is not None:
            doc["force_arcs_deg"] = [list(a) for a in self.force_arcs_deg]
        return doc


@dataclass(frozen=True)
class PlanUncertainty:
    """The task's sensing bounds the plan was made for."""

    position: Vector  #: U per dof (m or rad)
    force_magnitude: float  #: U_M (N)
    force_angle: float  #: U_phi (rad)


@dataclass(frozen=True)
class PlanSolution:
    """SOLGraph: its states, transitions, loops and the operator of each state."""

    states: tuple[str, ...]
    goals: tuple[str, ...]
    transitions: tuple[tuple[str, str], ...]
    operators: Mapping[str, PlanOperator]  #: state name -> operator (a read-only mapping)
    loops: tuple[PlanLoop, ...]
    common: PlanOperator | None  #: one operator for every state, when there is one


@dataclass(frozen=True)
class Plan:
    """A plan file's content."""

    task: str  #: the task's name
    task_file: str | None  #: the task file it was made from
    task_sha256: str | None  #: SHA-256 of that file's bytes
    seed: int
    dofs: tuple[str, ...]
    scale_length: float  #: L (m/rad)
    uncertainty: PlanUncertainty
    resolution: float  #: grid cell as a fraction of U
    surfaces: tuple[PlanSurface, ...]
    formations: tuple[PlanFormation, ...]
    states: tuple[PlanState, ...]
    cgraph: tuple[tuple[str, str], ...]  #: edges, each sorted, in sorted order
    initial: tuple[str, ...]
    solution: PlanSolution
    #: how the PF-states were found when not by the dense grid: ``on-demand`` (DESIGN.md §11); the
    #: file then also holds ``explored`` (cells labelled, FCL queries, LP solves, ...). ``None``: dense
    #: (the key is left out, so dense plan files are as before)
    method: str | None = None
    explored: Mapping[str, int] | None = None

    def to_document(self) -> dict:
        """The JSON document, keys in the file's order."""
        sol, u = self.solution, self.uncertainty
        return {
            "format": FORMAT, "task": self.task, "task_file": self.task_file, "task_sha256": self.task_sha256,
            "seed": self.seed, "dofs": list(self.dofs), "scale_length": self.scale_length,
            "uncertainty": {"position": list(u.position), "force_magnitude": u.force_magnitude,
                            "force_angle": u.force_angle},
            "resolution": self.resolution,
            **({"method": self.method, "explored": dict(self.explored or {})} if self.method is not None else {}),
            "surfaces": {s.letter: {"part": s.part, "normal": list(s.normal), "samples": s.samples}
                         for s in self.surfaces},
            "formations": {f.name: {"surfaces": list(f.surfaces), "kind": f.kind, "point": list(f.point)}
                           for f in self.formations},
            "states": [s.to_dict() for s in self.states],
            "cgraph": [list(e) for e in self.cgraph],
            "initial": list(self.initial),
            "solution": {
                "states": list(sol.states), "goals": list(sol.goals),
                "transitions": [list(t) for t in sol.transitions],
                "operators": {name: op.to_dict() for name, op in sol.operators.items()},
                "loops": [lp.to_dict() for lp in sol.loops],
                "common": sol.common.to_dict() if sol.common is not None else None,
            },
        }


def _spec(kind: type, values: Mapping[str, Any]) -> ModeSpec:
    args = {}
    for f in fields(kind):
        v = values[f.name]
        if f.name == "force_basis":
            v = tuple(tuple(row) for row in v)
        elif isinstance(v, (list, tuple)):
            v = tuple(v)
        args[f.name] = v
    return kind(**args)


def _spec_dict(spec: ModeSpec) -> dict:
    out = {}
    for f in fields(spec):
        v = getattr(spec, f.name)
        out[f.name] = [list(r) for r in v] if f.name == "force_basis" else list(v) if isinstance(v, tuple) else v
    return out
