"""The one place that normalises array input (like spatialmath's ``getvector``)."""

from __future__ import annotations

import math

import numpy as np


def getvector(value, dim: int | None = None, name: str = "value") -> np.ndarray:
    """Return ``value`` as a float vector of shape ``(dim,)``.

    Parameters
    ----------
    value : array_like
        Numbers; a scalar is accepted when ``dim == 1``.
    dim : int, optional
        The required length; any length when ``None``.
    name : str
        What the vector is, for the error message.

    Raises
    ------
    ValueError
        ``"<name>: expected shape (dim,), got (k,)"``.
    """
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (dim,):
        # the run-time path (a measured pose or force, 100 times a second): numpy's reductions
        # cost more than the check on so few numbers
        if not all(map(math.isfinite, value.tolist())):
            raise ValueError(f"{name}: expected finite numbers, got {value.tolist()}")
        return value
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise ValueError(f"{name}: expected a vector, got shape {arr.shape}")
    if dim is not None and arr.shape[0] != dim:
        raise ValueError(f"{name}: expected shape ({dim},), got ({arr.shape[0]},)")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: expected finite numbers, got {arr.tolist()}")
    return arr



def norm(v: np.ndarray) -> float:
    """``np.linalg.norm`` of a float vector, the same bits (the root of its dot product with itself),
    without numpy's dispatch: for the run-time paths that take it at every decision.

    >>> norm(np.array([3.0, 4.0]))
    5.0
    """
    return math.sqrt(v.dot(v))
