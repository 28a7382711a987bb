"""The degrees of freedom (DESIGN.md §2): their names, which turn, and their world axes.

A task's configuration lists its dofs in the order of ``task.dofs``, a subset of
:data:`ALL_DOFS`. Translations ``x, y, z`` are along the world axes (m); rotations
``rx, ry, rz`` about them (rad).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

ALL_DOFS = ("x", "y", "z", "rx", "ry", "rz")
#: the translational dofs, in world-axis order
TRANSLATIONS = ("x", "y", "z")
ROTATIONAL = frozenset({"rx", "ry", "rz"})


def world_axis(dof: str) -> int:
    """The world axis (0, 1, 2) of a translational dof.

    >>> world_axis("y")
    1

    Raises
    ------
    ValueError
        ``dof`` is not a translation.
    """
    if dof not in TRANSLATIONS:
        raise ValueError(f"dof {dof!r} is not a translation; expected one of {' '.join(TRANSLATIONS)}")
    return TRANSLATIONS.index(dof)


def world_axes(dofs: Sequence[str]) -> np.ndarray:
    """The world axis of each dof, shape (n,), for dofs that are all translations.

    >>> world_axes(("x", "z")).tolist()
    [0, 2]
    """
    return np.array([world_axis(d) for d in dofs])


def present_axes(dofs: Sequence[str]) -> list[int]:
    """The world axes along which some dof translates, in world order.

    >>> present_axes(("z", "x", "rz"))
    [0, 2]
    """
    return [i for i, d in enumerate(TRANSLATIONS) if d in dofs]


def translation_W(dofs: Sequence[str], values) -> np.ndarray:
    """The translational components of a dof vector as a world vector, shape (3,) (m).

    >>> translation_W(("x", "rz", "z"), [1.0, 5.0, 2.0]).tolist()
    [1.0, 0.0, 2.0]
    """
    out = np.zeros(3)
    for d, v in zip(dofs, values):
        if d in TRANSLATIONS:
            out[world_axis(d)] = v
    return out
