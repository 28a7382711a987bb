"""Run-time memo of the slices' box tests (:meth:`pfplan.on_demand.rotation_slices.RotationSlices.labels`), exact.

The executor asks the labels of a measured pose 100 times a second, and its identification asks up to 120 poses
round one reading (:mod:`pfplan.identification`); a part held still (pressed, jammed) is measured within a
micrometre of the last pose, decision after decision. A label is the union, over the lattice slices inside the
pose's rotation box, of the hypotheses whose pieces meet the translational box ``T ± U`` there. Per slice and
translation the answer depends on nothing else, and it changes only where ``T`` crosses one of the inequalities
of the test: a piece is met when its widened bounding box overlaps the box (3 axes, two inequalities each) and its
separating axes' intervals do (``c + r >= lo - TOL``, ``c - r <= hi + TOL`` with ``c = a · T``). Each inequality's
slack ``s`` is Lipschitz in ``T``: moving ``T`` by ``δ`` changes it by at most ``|a|_1 |δ|_∞`` (``|a|_1 = 1`` for
a bounding-box axis), so with ``z = s / |a|_1`` per inequality

* a piece met at ``T`` (every ``z >= 0``) is met at every ``T'`` with ``|T' - T|_∞ < min z``, and
* a piece missed at ``T`` (some ``z < 0``) is missed at every ``T'`` with ``|T' - T|_∞ < -min z``

(for a piece whose bounding box misses the box, the bounding-box inequalities alone give such a radius). The
slice's answer at ``T`` is its answer at every ``T'`` within the least ``|min z|`` over its pieces, less
:data:`SAFETY` for rounding (a slack's sign is its comparison's: a difference of two floats is zero only when
they are equal). So

* per slice the last :data:`KEPT` translations asked are kept with their answers and radii, and a (slice, ``T'``)
  pair within one's radius takes its answer; otherwise the slice's comparisons are made (as the piece index's
  path makes them, pair by pair) and kept;
* per pose, the label is kept with the lattice range of its rotation box (the slices it is the union over) and
  the least radius left over its slices; a pose with the same lattice range and its translation within that
  radius takes it.

Labels are bit for bit those of the full test.
"""

from __future__ import annotations

import math

import numpy as np

from pfplan.on_demand.pieces import TOL

#: (m) taken off every certified radius (the slacks' rounding is below 1e-15 m in a workspace of metres)
SAFETY = 1e-12
#: translations kept per slice, and per lattice range of a pose
KEPT = 4
POSES_KEPT = 16
#: lattice ranges kept (emptied when full)
RANGES_KEPT = 50_000


class SliceMemo:
    """The box tests of the slices of one :class:`~pfplan.on_demand.rotation_slices.RotationSlices`, kept by
    slice and translation with a certified radius, and the labels of poses by lattice range (module docstring).

    Parameters
    ----------
    Ut : (3,) the translational half-widths of the boxes asked (m).
    """

    def __init__(self, Ut: np.ndarray):
        self.Ut = np.asarray(Ut, dtype=float)
        self._kept: dict[tuple, list] = {}  #: slice index -> [(T as a list, radius, hypotheses met (array))]
        self._made: dict[tuple, tuple] = {}  #: slice index -> its arrays for the test (:meth:`_arrays`)
        self._poses: dict[tuple, list] = {}  #: lattice range -> [(T as a list, radius, hypotheses met (array))]

    def labels(self, slices, Q: np.ndarray) -> np.ndarray:
        """``slices.labels(Q)`` (``slices`` the :class:`RotationSlices` this memo belongs to; ``Q`` (k, 6)) from the
        memo where it certifies the answer."""
        lo, hi = slices.lattice_range(Q)
        T = Q[:, slices.t]
        found: list = [None] * len(Q)
        keys = [tuple(a) + tuple(b) for a, b in zip(lo.tolist(), hi.tolist())]
        for i, (key, Tl) in enumerate(zip(keys, T.tolist())):
            for Tc, radius, hyps in self._poses.get(key, ()):
                if max(abs(a - b) for a, b in zip(Tl, Tc)) < radius:
                    found[i] = hyps
                    break
        ask = [i for i, f in enumerate(found) if f is None]
        if ask:
            self._ask(slices, Q, T, ask, keys, found, (lo[ask], hi[ask]))
        out = np.zeros((len(Q), len(slices.keys)), dtype=bool)
        for i, hyps in enumerate(found):
            out[i, hyps] = True
        return out

    def _ask(self, slices, Q: np.ndarray, T: np.ndarray, ask: list, keys: list, found: list, ranges: tuple) -> None:
        """The labels of the poses ``Q[ask]`` (their lattice ranges ``ranges``) from the slices' kept tests (made
        where none certifies), put in ``found`` and kept by lattice range."""
        ks, rows = slices.slices_of(Q[ask], ranges)
        if not len(ks):
            for i in ask:
                found[i] = np.zeros(0, dtype=int)
            return
        for k in sorted(set(map(tuple, ks.tolist()))):  # np.unique(ks, axis=0)'s order: slices built in it
            slices.slice(k)
        hyps_of: list = [[] for _ in ask]
        left = [math.inf] * len(ask)
        done: dict = {}  # (slice, pose) -> (hypotheses, radius left): the poses that share a translation
        for k, row in zip(map(tuple, ks.tolist()), rows.tolist()):
            i = ask[row]
            pair = (k, T[i].tobytes())
            if pair not in done:
                done[pair] = self.hypotheses(k, slices.slices[k], T[i])
            hyps, radius = done[pair]
            hyps_of[row].append(hyps)
            left[row] = min(left[row], radius)
        if len(self._poses) >= RANGES_KEPT:
            self._poses.clear()
        for row, i in enumerate(ask):
            # with repeats (:meth:`labels` only sets their bits)
            found[i] = np.concatenate(hyps_of[row]) if hyps_of[row] else np.zeros(0, dtype=int)
            entries = self._poses.setdefault(keys[i], [])
            entries.insert(0, (T[i].tolist(), left[row], found[i]))
            del entries[POSES_KEPT:]

    def hypotheses(self, k: tuple, sl, T: np.ndarray) -> tuple[np.ndarray, float]:
        """The hypotheses (indices, with repeats) of the pieces of slice ``sl`` (lattice index ``k``) that the box
        ``T ± Ut`` meets, ``T`` (3,) in metres, and the radius about ``T`` within which they are the same."""
        Tl = T.tolist()
        entries = self._kept.setdefault(k, [])
        for Tc, radius, hyps in entries:
            d = max(abs(a - b) for a, b in zip(Tl, Tc))
            if d < radius:
                return hyps, radius - d
        hyps, radius = self._test(k, sl, T)
        entries.insert(0, (Tl, radius - SAFETY, hyps))
        del entries[KEPT:]
        return hyps, radius - SAFETY

    def _test(self, k: tuple, sl, T: np.ndarray) -> tuple[np.ndarray, float]:
        """The slice's box test at ``T`` (the comparisons of ``RotationSlices.labels``: a slack's sign is the
        comparison's, ``a - b`` and ``a + (-b)`` being the same float) and its certified radius."""
        if not len(sl.hyp):
            return sl.hyp, math.inf
        box, extents = self._arrays(k, sl)
        # (p,) bounding-box least slack: the six sums of each piece, their least (the box kept (6, p), so the least is
        # taken across six rows rather than along each piece's row of six: the same floats, a fifth of the time)
        bound = (box + np.concatenate([T + self.Ut, -(T - self.Ut)])[:, None]).min(axis=0)
        near = np.flatnonzero(bound >= 0)
        radius = float(np.abs(bound).min()) if len(near) < len(bound) else math.inf
        if not len(near):
            return sl.hyp[near], radius
        # boxes_meet's comparisons: c + r >= lo - TOL and c - r <= hi + TOL, c = a . T as it computes it
        c = np.einsum("mi,mai->ma", np.repeat(T[None], len(near), axis=0), sl.axes[near])
        rn, lo, hi, l1 = extents[:, near]  # one gather for the four
        z = np.minimum(((c + rn) - lo) / l1, (hi - (c - rn)) / l1).min(axis=1)
        met = z >= 0
        z = np.minimum(z, bound[near])  # a near piece's bounding-box inequalities hold, and count too
        radius = min(radius, float(np.abs(z).min()))
        return sl.hyp[near[met]], radius

    def _arrays(self, k: tuple, sl) -> tuple:
        """Per slice, made once: (6, p) ``[-(box_lo - TOL), box_hi + TOL]`` (a row per bound), and (4, p, A) the
        axes' ``|a| · Ut``, ``lo - TOL``, ``hi + TOL`` and ``|a|_1`` (1 for the padding: zero axes, infinite
        extents)."""
        found = self._made.get(k)
        if found is None:
            l1 = np.abs(sl.axes).sum(axis=2)
            box = np.concatenate([-(sl.box_lo - TOL), sl.box_hi + TOL], axis=1)
            found = self._made[k] = (np.ascontiguousarray(box.T),
                                     np.stack([np.abs(sl.axes) @ self.Ut, sl.lo - TOL, sl.hi + TOL,
                                               np.where(l1 > 0, l1, 1.0)]))
        return found
