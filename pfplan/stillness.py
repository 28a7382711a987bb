"""Stillness: how long a measured pose has stayed put (jam and stall detection)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class StillWatch:
    """Watches a pose for having stayed within ``tol`` (per dof) of where it settled.

    Mutable by design: one watch per run, fed every decision.

    >>> w = StillWatch(tol=0.1, duration=1.0)
    >>> [w.update(t, np.zeros(2)) for t in (0.0, 0.5, 1.0)]
    [False, False, True]
    >>> w = StillWatch(tol=0.001, duration=1.0, scales=np.array([1.0, 0.02]))  # a turn of 0.04 rad is 0.8 mm
    >>> [w.update(t, np.array([0.0, 0.04 * t])) for t in (0.0, 0.5, 1.0)]
    [False, False, True]
    """

    tol: float  #: largest move per dof that still counts as still (m, scaled: dof units times ``scales``)
    duration: float  #: how long still means stuck (s)
    since: float | None = None  #: when the pose settled (None: not watching)
    q: np.ndarray | None = None  #: where it settled
    scales: np.ndarray | None = None  #: (n,) dof units → scaled coordinates (DESIGN.md §2); None: all 1

    def reset(self) -> None:
        """Forget where the pose settled (the next :meth:`update` starts watching afresh)."""
        self.since = None

    def update(self, t: float, q: np.ndarray) -> bool:
        """Whether the pose ``q`` at time ``t`` has been still for ``duration``."""
        if (self.since is not None and type(q) is np.ndarray and q.dtype == np.float64 and q.ndim == 1
                and type(self.q) is np.ndarray and q.shape == self.q.shape
                and (self.scales is None or type(self.scales) is np.ndarray and self.scales.shape == q.shape)):
            # the run-time path (every decision): the same floats as the numpy expression below (each
            # |q_i - q0_i| * s_i the same operations, a maximum exact) without numpy's per-call cost; a NaN,
            # which numpy's maximum and Python's place differently, takes the numpy path
            s = self.scales.tolist() if self.scales is not None else (1.0,) * len(q)
            moves = [abs(a - b) * c for a, b, c in zip(q.tolist(), self.q.tolist(), s)]
            if all(x == x for x in moves):
                if max(moves) > self.tol:
                    self.since, self.q = t, q.copy()
                    return False
                return t - self.since >= self.duration
        scales = 1.0 if self.scales is None else self.scales
        if self.since is None or np.max(np.abs(q - self.q) * scales) > self.tol:
            self.since, self.q = t, np.asarray(q, float).copy()
            return False
        return t - self.since >= self.duration
