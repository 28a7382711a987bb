"""Box–box overlap settled without FCL where a separating-axis margin decides it (pure numpy).

FCL's ``collide`` of two boxes (``boxBoxIntersect``, the dedicated routine the default
libccd solver uses for a box pair) is the separating-axis test of the 15 axes: the three
face normals of each box and the nine cross products of their edge directions, each as

    s = |tmp| - radius      (unnormalized: the cross products are not scaled to unit length)

and it reports a collision exactly when no axis gives ``s > 0``. (It pads the ``|R|`` terms
of the nine edge axes by a small positive amount, which only makes those ``s`` smaller.)
:func:`box_pair_decisions` evaluates the same 15 quantities for many poses of the first box
at once and decides a pose only where rounding cannot change FCL's answer:

* **apart**: some face axis has ``s > margin``, or some edge axis has ``s`` above ``margin``
  plus the most FCL's padding can take off it (:data:`PAD` times the four half sides in its
  radius): FCL's ``s`` for that axis is positive too, and FCL returns "no collision" (any
  separating axis does);
* **overlapping**: every face axis has ``s < -margin`` and every edge axis has
  ``s < -margin`` or is exactly degenerate (both entries of ``R = R1ᵀR2`` it uses are exact
  zeros, so FCL's ``tmp`` is 0 and its padded radius is not negative: ``s > 0`` is false):
  no axis separates in FCL either, so it reports a collision.

Everything else (within ``margin`` of touching, or of the padding on an edge axis) is left to
FCL. ``margin`` (m) must exceed the rounding of these sums (about 1e-16 of the parts' size and
distance); :data:`MARGIN` is 1e-12 m. The first box's poses are the ones FCL holds (the same
rotation matrix and translation set on its object), the second box's are read back from its
FCL object (``getRotation`` / ``getTranslation``). Tested against FCL on random and
near-touching poses (tests/test_box_overlap.py).
"""

from __future__ import annotations

import numpy as np

#: how far (m) from touching a separating-axis value must be to decide a pose without FCL
MARGIN = 1e-12

#: the most FCL pads each ``|R|`` term of an edge axis by (older releases add 1e-6; newer ones
#: ``10 eps max(1, half sides)``)
PAD = 1e-6

#: for axis i of the first box: the other two axes (a, b) in FCL's order of the cross products
_OTHER = ((1, 2), (2, 0), (0, 1))


def box_pair_decisions(R1: np.ndarray, T1: np.ndarray, side1: np.ndarray, R2: np.ndarray, T2: np.ndarray,
                       side2: np.ndarray, margin: float = MARGIN) -> tuple[np.ndarray, np.ndarray]:
    """Which poses of box 1 FCL's ``collide`` surely finds apart from, or overlapping, box 2.

    Parameters
    ----------
    R1, T1 : (k, 3, 3) rotations and (k, 3) centres of box 1 (world).
    side1 : (3,) its full side lengths (``fcl.Box.side``).
    R2, T2 : (3, 3) and (3,) the pose of box 2 (world).
    side2 : (3,) its side lengths.
    margin : how far from zero every deciding value must be (m).

    Returns
    -------
    (apart, overlapping) : two (k,) bool arrays, never both true; a pose with neither is
    undecided (ask FCL).

    >>> I = np.eye(3)[None]
    >>> apart, over = box_pair_decisions(np.repeat(I, 3, 0), np.array([[2.0, 0, 0], [0.5, 0, 0], [1.0, 0, 0]]),
    ...                                  np.ones(3), np.eye(3), np.zeros(3), np.ones(3))
    >>> apart.tolist(), over.tolist()
    ([True, False, False], [False, True, False])
    """
    R1 = np.asarray(R1, dtype=float)
    A, B = 0.5 * np.asarray(side1, dtype=float), 0.5 * np.asarray(side2, dtype=float)
    p = np.asarray(T2, dtype=float)[None, :] - np.asarray(T1, dtype=float)  # (k, 3) box 1 centre -> box 2 centre
    pp = np.einsum("kji,kj->ki", R1, p)  # p in box 1's frame
    R = np.einsum("kji,jl->kil", R1, np.asarray(R2, dtype=float))  # R1ᵀ R2
    Q = np.abs(R)
    face = np.concatenate([
        np.abs(pp) - (Q @ B + A),  # axes of box 1: |pp_i| - (Q[i, :] . B + A_i)
        np.abs(p @ np.asarray(R2, dtype=float)) - (np.einsum("kij,i->kj", Q, A) + B),  # axes of box 2
    ], axis=1)
    apart = np.any(face > margin, axis=1)
    overlapping = np.all(face < -margin, axis=1)
    open_ = np.flatnonzero(~apart)  # the edge axes only where no face axis has decided "apart"
    pp, R, Q = pp[open_], R[open_], Q[open_]
    over, edge_apart = overlapping[open_], np.zeros(len(open_), dtype=bool)
    for i, (a, b) in enumerate(_OTHER):
        for j, (c, d) in enumerate(_OTHER):
            tmp = pp[:, b] * R[:, a, j] - pp[:, a] * R[:, b, j]
            radius = A[a] * Q[:, b, j] + A[b] * Q[:, a, j] + B[c] * Q[:, i, d] + B[d] * Q[:, i, c]
            degenerate = (R[:, a, j] == 0.0) & (R[:, b, j] == 0.0)
            s = np.abs(tmp) - radius
            over &= (s < -margin) | degenerate
            edge_apart |= s > margin + PAD * (A[a] + A[b] + B[c] + B[d])
    apart[open_] = edge_apart
    overlapping[open_] = over & ~edge_apart
    overlapping[apart] = False
    return apart, overlapping
