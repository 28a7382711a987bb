"""The value checks of the task schema (:mod:`pfplan.spec`, :mod:`pfplan.part_schema`).

Each check returns the value converted (a float, a tuple of floats, the mapping) or raises a
:class:`~pfplan.errors.TaskError` whose message is one line: ``key: what is allowed, got value``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from pfplan.errors import TaskError
from pfplan.task_yaml import show as _show


def fail(key: str, value: Any, allowed: str) -> TaskError:
    return TaskError(f"{key}: {allowed}, got {_show(value)}")


def mapping(value: Any, key: str, allowed_keys: tuple[str, ...], required: tuple[str, ...] = ()) -> dict:
    if not isinstance(value, dict):
        raise fail(key, value, "expected a mapping")
    for k in value:
        if k not in allowed_keys:
            name = k if isinstance(k, str) and k.isprintable() and k.strip() == k and k else repr(k)
            where = f"{key}.{name}" if key else name
            raise TaskError(f"{where}: unknown key; allowed keys here: {', '.join(allowed_keys)}")
    for k in required:
        if k not in value:
            where = f"{key}.{k}" if key else k
            raise TaskError(f"{where}: missing (required)")
    return value


def number(value: Any, key: str, minimum: float | None = None, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise fail(key, value, "expected a number")
    if positive and value <= 0:
        raise fail(key, value, "expected a positive number")
    if minimum is not None and value < minimum:
        raise fail(key, value, f"expected a number >= {minimum}")
    return float(value)


def vector(value: Any, key: str, length: int | None, what: str = "numbers", nonneg: bool = False,
            positive: bool = False) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or any(
        isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in value
    ):
        raise fail(key, value, f"expected a list of {length if length else ''} {what}".replace("  ", " "))
    if length is not None and len(value) != length:
        raise fail(key, list(value), f"expected {length} {what}")
    if positive and any(v <= 0 for v in value):
        raise fail(key, list(value), "expected positive numbers")
    if nonneg and any(v < 0 for v in value):
        raise fail(key, list(value), "expected numbers >= 0")
    return tuple(float(v) for v in value)


def rank(rows: list[list[float]], tol: float = 1e-9) -> int:
    """Numerical rank of a few 3-vectors."""
    return int(np.linalg.matrix_rank(np.asarray(rows, dtype=float), tol=tol)) if rows else 0


def string(value: Any, key: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise fail(key, value, "expected a non-empty string")
    return value
