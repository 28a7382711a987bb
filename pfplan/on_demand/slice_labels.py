"""The label queries over a turn's slices (DESIGN.md §11): which hypotheses a box ``q_hat ± U`` meets.

:class:`SliceLabels` answers them from the pieces :class:`~pfplan.on_demand.slices.SliceModel` built
(its ``slices``: per turn, per hypothesis, the pieces' segment ends or None), and fills each
hypothesis's points once the model is final.
"""

from __future__ import annotations

import numpy as np

from pfplan.on_demand.slice_geometry import BOX_TOL, segments_meet_boxes


class SliceLabels:
    """The queries of :class:`~pfplan.on_demand.slices.SliceModel`, over what it built.

    They read the model's ``hypotheses``, ``slices`` (turn -> per hypothesis its pieces or None),
    ``lattice``, ``special``, ``domain``, ``U``, ``r``, ``t``, ``delta``, ``theta0``, ``sub`` and
    ``_stack`` (None until :meth:`_stacked` runs), and slice turns off the lattice with its ``_compute``.
    """

    def _stacked(self):
        """Per hypothesis: the turn of every piece and the pieces' ends, sorted by turn."""
        if self._stack is None:
            stack = []
            thetas = sorted(self.slices)
            for h in range(len(self.hypotheses)):
                tt, P0, P1 = [], [], []
                for th in thetas:
                    p = self.slices[th][h]
                    if p is not None:
                        tt.append(np.full(len(p[0]), th))
                        P0.append(p[0])
                        P1.append(p[1])
                if tt:
                    stack.append((np.concatenate(tt), np.vstack(P0), np.vstack(P1)))
                else:
                    stack.append((np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2))))
            self._stack = stack
        return self._stack

    def labels(self, Q: np.ndarray) -> np.ndarray:
        """(k, H) bool: whether the box ``Q[i] ± U`` meets each hypothesis.

        The slices in the box's turns: the lattice's and the special turns inside it, and its two
        ends (on the lattice for a grid cell's box; computed for this query otherwise). A box that
        reaches past the lattice (a measured turn beyond the domain widened by U, at run time) gets
        slices of its own at the lattice's spacing.
        """
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        out = np.zeros((len(Q), len(self.hypotheses)), dtype=bool)
        if not self.hypotheses:
            return out
        lo, hi = Q[:, self.r] - self.U[self.r], Q[:, self.r] + self.U[self.r]
        eps = 1e-9 * self.delta
        T, Ut = Q[:, self.t], self.U[self.t]
        stack = self._stacked()
        groups: dict = {}
        for i, key in enumerate(zip(np.round(lo, 15).tolist(), np.round(hi, 15).tolist())):
            groups.setdefault(key, []).append(i)
        for (a, b), rows in groups.items():
            rows = np.asarray(rows)
            if a < self.lattice[0] - eps or b > self.lattice[-1] + eps:  # beyond the lattice: its own slices
                own = np.linspace(a, b, int(np.ceil((b - a) / self.delta)) + 1)
                own = [th for th in own if not self.lattice[0] - eps <= th <= self.lattice[-1] + eps]
            else:
                own = [th for th in (a, b) if np.min(np.abs(self.lattice - th)) > eps]
            extra = self._compute(own, self.hypotheses) if own else {}
            for h, hyp in enumerate(self.hypotheses):
                tt, P0, P1 = stack[h]
                i0, i1 = np.searchsorted(tt, a - eps, "left"), np.searchsorted(tt, b + eps, "right")
                parts = [(P0[i0:i1], P1[i0:i1])] if i1 > i0 else []
                parts += [extra[th][h] for th in extra if extra[th][h] is not None]
                if parts:
                    S0, S1 = np.vstack([p[0] for p in parts]), np.vstack([p[1] for p in parts])
                    out[rows, h] = segments_meet_boxes(T[rows], S0, S1, Ut)
        return out

    def witness(self, q_hat: np.ndarray, h: int) -> np.ndarray | None:
        """A configuration (n,) of hypothesis ``h``'s set in the box ``q_hat ± U`` on one of its slices
        (the middle of where a piece crosses the box), or None when the slices hold none."""
        q_hat = np.asarray(q_hat, dtype=float)
        lo, hi = q_hat[self.r] - self.U[self.r], q_hat[self.r] + self.U[self.r]
        Ut, t_hat = self.U[self.t], q_hat[self.t]
        for th in sorted(self.slices):
            p = self.slices[th][h]
            if p is None or not (lo - 1e-9 * self.delta <= th <= hi + 1e-9 * self.delta):
                continue
            for a, b in zip(*p):
                s_lo, s_hi = 0.0, 1.0
                for i in range(2):
                    d = (b[i] - a[i]) / Ut[i]
                    z = (a[i] - t_hat[i]) / Ut[i]
                    if abs(d) < 1e-15:
                        if abs(z) > 1.0 + BOX_TOL:
                            s_lo = np.inf
                        continue
                    s1, s2 = sorted(((-1.0 - BOX_TOL - z) / d, (1.0 + BOX_TOL - z) / d))
                    s_lo, s_hi = max(s_lo, s1), min(s_hi, s2)
                if s_lo <= s_hi:
                    q = np.zeros(len(self.U))
                    q[self.t] = a + 0.5 * (s_lo + s_hi) * (b - a)
                    q[self.r] = th
                    return q
        return None

    def meets(self, q_hat: np.ndarray, h: int) -> bool:
        """Whether the box ``q_hat ± U`` meets hypothesis ``h``."""
        return bool(self.labels(np.asarray(q_hat, dtype=float)[None])[0, h])

    # ---------------------------------------------------------------- the hypotheses' points

    def finish(self, step: np.ndarray) -> None:
        """Fill each hypothesis's ``points`` (configurations of ``C_h`` in the domain: the pieces' ends
        and points along them at most ``step`` apart, on every other slice of ``SUB / 2`` and on the
        special turns) and ``middle``."""
        lo, hi = self.domain[:, 0], self.domain[:, 1]
        every = max(1, self.sub // 2)
        thetas = [th for th in sorted(self.slices)
                  if th in self.special or abs(round((th - self.theta0) / self.delta) % every) < 1e-9]
        st = float(np.min(step[self.t]))
        for h, hyp in enumerate(self.hypotheses):
            rows = []
            for th in thetas:
                p = self.slices[th][h]
                if p is None:
                    continue
                for a, b in zip(*p):
                    m = max(1, int(np.ceil(np.linalg.norm(b - a) / st)))
                    s = np.linspace(0.0, 1.0, m + 1)[:, None]
                    q = np.zeros((m + 1, len(self.U)))
                    q[:, self.t] = a + s * (b - a)
                    q[:, self.r] = th
                    rows.append(q)
            pts = np.vstack(rows) if rows else np.zeros((0, len(self.U)))
            inside = np.all((pts >= lo - 1e-12) & (pts <= hi + 1e-12), axis=1)
            hyp.points = pts[inside] if inside.any() else pts
            hyp.middle = hyp.points[len(hyp.points) // 2] if len(hyp.points) else None
