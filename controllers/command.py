"""Commands: what a policy asks the controller to do, one control mode at a time.

A :class:`Command` is a mode plus the spec dict of DESIGN.md §6 for that mode. Vectors
(directions, force normals) are in **scaled coordinates** (rotational components
multiplied by ``L``, DESIGN.md §2); speeds in m/s (scaled), forces in N (scaled).

- ``damping``: ``{"direction": δ, "speed": s, "admittance": A}``
- ``stiffness``: ``{"direction": δ, "stiffness": K, "lead": ℓ}``
- ``hybrid``: ``{"force_basis": [[…], …], "force": F_d, "velocity_direction": δ_t, "speed": s}``
- ``stop``: ``{}`` — hold the position measured when the stop began.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from pfplan.outcomes import Outcome
from pfplan.spec import MODES as CONTROL_MODES

#: the control modes and ``stop``
MODES = (*CONTROL_MODES, "stop")

_KEYS = {
    "damping": ("direction", "speed", "admittance"),
    "stiffness": ("direction", "stiffness", "lead"),
    "hybrid": ("force_basis", "force", "velocity_direction", "speed"),
    "stop": (),
}


@dataclass(frozen=True)
class Command:
    """One command for the controllers.

    Attributes
    ----------
    mode : one of :data:`MODES`.
    spec : the mode's spec dict (DESIGN.md §6), keys as in the module doc.
    state : the PF-state name the policy believes it is in (for logs and the recording).
    outcome : when not None, the policy's verdict (a :class:`pfplan.outcomes.Outcome`); it ends
        a trial, and the controller holds position.
    """

    mode: str
    spec: Mapping[str, Any] = field(default_factory=dict)
    state: str | None = None
    outcome: Outcome | None = None

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"Command.mode: expected one of {', '.join(MODES)}, got {self.mode!r}")
        missing = [k for k in _KEYS[self.mode] if k not in self.spec]
        extra = [k for k in self.spec if k not in _KEYS[self.mode]]
        if missing or extra:
            raise ValueError(f"Command.spec for {self.mode}: expected keys {list(_KEYS[self.mode])}, "
                             f"missing {missing}, unknown {extra}")

    def __deepcopy__(self, memo) -> "Command":
        # immutable by contract; Drake copies abstract state values every step
        return self

    @property
    def direction(self) -> np.ndarray | None:
        """The commanded motion direction (scaled), or None for ``stop``."""
        if self.mode in ("damping", "stiffness"):
            return np.asarray(self.spec["direction"], float)
        if self.mode == "hybrid":
            return np.asarray(self.spec["velocity_direction"], float)
        return None

    @classmethod
    def damping(cls, direction, speed: float, admittance: float, **kw) -> "Command":
        return cls("damping", {"direction": _unit(direction), "speed": float(speed),
                               "admittance": float(admittance)}, **kw)

    @classmethod
    def stiffness(cls, direction, stiffness: float, lead: float, **kw) -> "Command":
        return cls("stiffness", {"direction": _unit(direction), "stiffness": float(stiffness),
                                 "lead": float(lead)}, **kw)

    @classmethod
    def hybrid(cls, force_basis, force: float, velocity_direction, speed: float, **kw) -> "Command":
        basis = [list(map(float, b)) for b in force_basis]
        return cls("hybrid", {"force_basis": basis, "force": float(force),
                              "velocity_direction": _unit(velocity_direction), "speed": float(speed)}, **kw)

    @classmethod
    def stop(cls, **kw) -> "Command":
        return cls("stop", {}, **kw)


#: ``policy(t, q_meas, f_meas) -> Command``; ``q_meas`` in dof units, ``f_meas`` scaled (N)
Policy = Callable[[float, np.ndarray, np.ndarray], Command]


def constant_policy(command: Command) -> Policy:
    """A policy that always returns ``command``."""
    return lambda t, q, f: command


def _unit(v) -> list[float]:
    v = np.asarray(v, float).ravel()
    n = np.linalg.norm(v)
    if not np.isfinite(n) or n == 0:
        raise ValueError(f"direction: expected a non-zero vector, got {v.tolist()}")
    return (v / n).tolist()
