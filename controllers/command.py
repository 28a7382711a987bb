"""Commands: what a policy asks the controller to do, one control mode at a time.

A :class:`Command` is a mode plus that mode's spec (DESIGN.md §6), one of the plan
model's :class:`~pfplan.plan_model.DampingSpec`, :class:`~pfplan.plan_model.StiffnessSpec`
or :class:`~pfplan.plan_model.HybridSpec`; ``stop`` has none and holds the position
measured when the stop began. Vectors (directions, force normals) are in **scaled
coordinates** (rotational components multiplied by ``L``, DESIGN.md §2); speeds in m/s
(scaled), forces in N (scaled).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from pfplan.arrays import norm

from pfplan.outcomes import Outcome
from pfplan.plan_model import SPEC_TYPES, DampingSpec, HybridSpec, ModeSpec, StiffnessSpec
from pfplan.spec import MODES as CONTROL_MODES

#: the control modes and ``stop``
MODES = (*CONTROL_MODES, "stop")


@dataclass(frozen=True)
class Command:
    """One command for the controllers.

    Attributes
    ----------
    mode : one of :data:`MODES`.
    spec : the mode's spec (None for ``stop``).
    state : the PF-state name the policy believes it is in (for logs and the recording).
    outcome : when not None, the policy's verdict (a :class:`pfplan.outcomes.Outcome`); it ends
        a trial, and the controller holds position.
    """

    mode: str
    spec: ModeSpec | None = None
    state: str | None = None
    outcome: Outcome | None = None

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"Command.mode: expected one of {', '.join(MODES)}, got {self.mode!r}")
        kind = SPEC_TYPES.get(self.mode)
        if not (self.spec is None if kind is None else isinstance(self.spec, kind)):
            want = f"a {kind.__name__}" if kind is not None else "None"
            raise ValueError(f"Command.spec for {self.mode}: expected {want}, got {type(self.spec).__name__}")

    def __deepcopy__(self, memo) -> "Command":
        # immutable by contract; Drake copies abstract state values every step
        return self

    @property
    def direction(self) -> np.ndarray | None:
        """The commanded motion direction (scaled), or None for ``stop``."""
        if isinstance(self.spec, (DampingSpec, StiffnessSpec)):
            return np.asarray(self.spec.direction, float)
        if isinstance(self.spec, HybridSpec):
            return np.asarray(self.spec.velocity_direction, float)
        return None

    @classmethod
    def damping(cls, direction, speed: float, admittance: float, **kw) -> "Command":
        return cls("damping", DampingSpec(_unit(direction), float(speed), float(admittance)), **kw)

    @classmethod
    def stiffness(cls, direction, stiffness: float, lead: float, **kw) -> "Command":
        return cls("stiffness", StiffnessSpec(_unit(direction), float(stiffness), float(lead)), **kw)

    @classmethod
    def hybrid(cls, force_basis, force: float, velocity_direction, speed: float, **kw) -> "Command":
        basis = tuple(tuple(map(float, b)) for b in force_basis)
        return cls("hybrid", HybridSpec(basis, float(force), _unit(velocity_direction), float(speed)), **kw)

    @classmethod
    def stop(cls, **kw) -> "Command":
        return cls("stop", None, **kw)


#: ``policy(t, q_meas, f_meas) -> Command``; ``q_meas`` in dof units, ``f_meas`` scaled (N)
Policy = Callable[[float, np.ndarray, np.ndarray], Command]


def constant_policy(command: Command) -> Policy:
    """A policy that always returns ``command``."""
    return lambda t, q, f: command


def _unit(v) -> tuple[float, ...]:
    v = np.asarray(v, float).ravel()
    n = norm(v)  # np.linalg.norm's bits, without its dispatch (a spiral's command each decision)
    if not np.isfinite(n) or n == 0:
        raise ValueError(f"direction: expected a non-zero vector, got {v.tolist()}")
    return tuple((v / n).tolist())
