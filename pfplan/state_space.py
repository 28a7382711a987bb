"""The state space the planner and the executor work in (DESIGN.md §3-5): one interface,
implemented today by the dense grid.

:class:`StateSpace` is what the planner (:mod:`pfplan.planner`, :mod:`pfplan.loops`) and
the executor (:mod:`pfplan.executor`) may ask of the PF-states of a task: the SP label and
the SP of a measured configuration, the PF-state of an observation, the CGraph neighbours
of a state and the frontier normals between two, the possible successors of a state under
each candidate direction (and the directions that fail there), the initial and the goal
states. None of it says how the states were found, so the on-demand method of DESIGN.md
§11 is a second implementation of it: its ``states`` are those explored so far, and it may
explore when asked for a state's neighbours or successors.

:class:`DenseStateSpace` implements it over the dense method's
:class:`~pfplan.pfstates.Partition` (a grid of measured configurations), its CGraph and
frontiers (:mod:`pfplan.cgraph`) and its eagerly built
:class:`~pfplan.operators.TransitionModel`.

Vectors are in scaled coordinates (DESIGN.md §2); configurations in dof units.
"""

from __future__ import annotations

from typing import Mapping, Protocol, Sequence, runtime_checkable

import networkx as nx
import numpy as np

from pfplan.cgraph import Frontiers
from pfplan.friction import friction_damper
from pfplan.directions import Directions
from pfplan.operator_sets import central_direction
from pfplan.operators import TransitionModel, held_normals, held_tangents
from pfplan.pfstates import Partition, PFState
from pfplan.spec import Task


@runtime_checkable
class StateSpace(Protocol):
    """The PF-states of a task as the planner and the executor see them."""

    task: Task
    dirs: Directions  #: the candidate directions every mask below is over, (M,)

    @property
    def states(self) -> Sequence[PFState]:
        """The states known so far, in index order (the dense method: all of them)."""

    def state(self, name: str) -> PFState:
        """The state called ``name`` (``KeyError`` when there is none)."""

    def label(self, q_hat: np.ndarray) -> int:
        """The SP label of a measured configuration (n,): a bit mask of hypotheses."""

    def sp_of(self, q_hat: np.ndarray) -> int | None:
        """The SP of a measured configuration, ``None`` outside the uncertain contact subspace."""

    def classify(self, q_hat: np.ndarray, f_hat: np.ndarray) -> PFState | None:
        """The PF-state of an observation (configuration (n,), generalized force (n,), N)."""

    def neighbours(self, name: str) -> list[str]:
        """The CGraph neighbours of a state."""

    def frontier_normals(self, a: str, b: str) -> np.ndarray:
        """(k, n) unit normals of the frontier from the SP of ``a`` into that of ``b``
        (scaled; ``(0, n)`` when the SPs share no frontier, or are one SP)."""

    def successors(self, name: str) -> Mapping[str, np.ndarray]:
        """Possible successor -> (M,) bool: the directions that may produce it."""

    def bad(self, name: str) -> np.ndarray:
        """(M,) bool: the directions that jam in ``name`` or leave the workspace from it."""

    def successor_set(self, name: str, mask: np.ndarray) -> set[str]:
        """The possible successors of ``name`` under any direction of ``mask`` (M,)."""

    def successor_count(self, name: str) -> np.ndarray:
        """(M,) the number of possible successors of each direction."""

    def central_direction(self, mask: np.ndarray) -> tuple[np.ndarray, float]:
        """The direction of ``mask`` (M,) farthest from its boundary, and that angle (rad)."""

    def comes_to_rest(self, name: str, direction: np.ndarray) -> bool:
        """Whether commanding ``direction`` (unit, scaled) in force state ``name`` may stop the
        part: the damper motion (with the task's friction) of one of its hypotheses is zero (pressed
        into a concave formation, or inside the friction cone: under a turn below six dofs the exact one,
        :func:`pfplan.operators.held_tangents`, and for one contact the widened one too,
        :data:`pfplan.damper_motion.ROUND_STICKS`)."""

    def initial_states(self) -> list[str]:
        """The null states whose SP meets the start region widened by U (DESIGN.md §5.1)."""

    def goal_states(self) -> set[str]:
        """The goal states known so far (DESIGN.md §3, 'Goal states')."""

    def sp_centres(self) -> dict[int, np.ndarray]:
        """The centre (scaled coordinates, (n,)) of each SP known so far, by SP index."""


class DenseStateSpace:
    """:class:`StateSpace` over the dense method: a partition, its CGraph and transitions.

    Parameters
    ----------
    part : the PF-states on the grid of measured configurations.
    cgraph : their contiguity (:func:`pfplan.cgraph.build_cgraph`).
    frontiers : the SP frontiers it rests on.
    model : the successors of every state (:func:`pfplan.operators.build_transitions`).
    """

    def __init__(self, part: Partition, cgraph: nx.Graph, frontiers: Frontiers, model: TransitionModel):
        self.part = part
        self.cgraph = cgraph
        self.frontiers = frontiers
        self.model = model
        self.task = part.task
        self.dirs = part.dirs
        self._by_name = {s.name: s for s in part.states}
        self._centres: dict[int, np.ndarray] | None = None
        self._central: dict[bytes, tuple[np.ndarray, float]] = {}
        self._rest: dict[tuple[str, bytes], bool] = {}
        #: (SP, hypothesis) -> its normals there and their tangents (None: the widened cone, :func:`held_tangents`)
        self._sp_normals: dict[tuple[int, int], tuple] = {}

    @property
    def states(self) -> Sequence[PFState]:
        return self.part.states

    def state(self, name: str) -> PFState:
        return self._by_name[name]

    def label(self, q_hat: np.ndarray) -> int:
        return int(self.part.cs.labels(np.asarray(q_hat, dtype=float)[None])[0])

    def sp_of(self, q_hat: np.ndarray) -> int | None:
        return self.part.sp_of(q_hat)

    def classify(self, q_hat: np.ndarray, f_hat: np.ndarray) -> PFState | None:
        return self.part.classify(q_hat, f_hat)

    def neighbours(self, name: str) -> list[str]:
        return list(self.cgraph.neighbors(name))

    def frontier_normals(self, a: str, b: str) -> np.ndarray:
        sa, sb = self.state(a).sp, self.state(b).sp
        nrm = self.frontiers.normals.get((sa, sb)) if sa != sb else None
        return nrm if nrm is not None else np.zeros((0, self.task.n))

    def successors(self, name: str) -> Mapping[str, np.ndarray]:
        return self.model.successors[name]

    def bad(self, name: str) -> np.ndarray:
        return self.model.bad(name)

    def successor_set(self, name: str, mask: np.ndarray) -> set[str]:
        return self.model.successor_set(name, mask)

    def central_direction(self, mask: np.ndarray) -> tuple[np.ndarray, float]:
        key = mask.tobytes()  # re-plans meet the same sets again: computed once each
        if key not in self._central:
            self._central[key] = central_direction(self.dirs, mask, self.task.rotational)
        return self._central[key]

    def successor_count(self, name: str) -> np.ndarray:
        return self.model.successor_count(name)

    def comes_to_rest(self, name: str, direction: np.ndarray) -> bool:
        key = (name, np.asarray(direction, dtype=float).tobytes())  # each re-plan asks again
        if key not in self._rest:
            cs, s = self.part.cs, self.state(name)
            q_s = self.part.sp_configuration(s.sp)
            rest = False
            for h in s.hypotheses:
                if (s.sp, h) not in self._sp_normals:  # asked for every direction of every state of the SP
                    self._sp_normals[(s.sp, h)] = (held_normals(self.part, s.sp, h, q_s),
                                                   held_tangents(self.part, s.sp, h, q_s))
                normals, tangents = self._sp_normals[(s.sp, h)]
                v, _, _ = friction_damper(direction, normals, self.task.friction, tangents,
                                          convex=cs.hypotheses[h].convex)
                rest |= bool(np.linalg.norm(v) < 1e-6)
                if tangents is not None and len(normals) == 1 and not rest:  # as DamperMotion.of (ROUND_STICKS)
                    v, _, _ = friction_damper(direction, normals, self.task.friction)
                    rest |= bool(np.linalg.norm(v) < 1e-6)
            self._rest[key] = rest
        return self._rest[key]

    def initial_states(self) -> list[str]:
        part = self.part
        return [part.states[part.null_of[sp]].name for sp in start_sps(part)]

    def goal_states(self) -> set[str]:
        return {s.name for s in self.part.states if s.goal}

    def sp_centres(self) -> dict[int, np.ndarray]:
        """The mean of each SP's cell centres."""
        if self._centres is None:
            part = self.part
            grid = part.sp_grid.ravel()
            X = part.centres() * part.cs.scales
            self._centres = {int(sp): X[grid == sp].mean(axis=0) for sp in np.unique(grid[grid >= 0])}
        return self._centres


def start_sps(part) -> list[int]:
    """The SPs (indices, sorted) that meet the task's start region widened by U (DESIGN.md §5.1)."""
    task = part.task
    c = np.asarray(task.start.configuration)
    half = np.asarray(task.start.spread) + part.cs.U
    lo = np.floor((c - half - part.origin) / part.cell).astype(int)
    hi = np.ceil((c + half - part.origin) / part.cell).astype(int)
    shape = np.array(part.sp_grid.shape)
    lo, hi = np.clip(lo, 0, shape - 1), np.clip(hi, 0, shape - 1)
    win = part.sp_grid[tuple(slice(a, b + 1) for a, b in zip(lo, hi))]
    return sorted(set(win[win >= 0].tolist()))
