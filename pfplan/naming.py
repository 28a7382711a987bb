"""Unique display names: a name met again gets the suffix ``_2``, ``_3``, … in order."""

from __future__ import annotations

from collections.abc import Iterable


def unique_names(names: Iterable[str]) -> list[str]:
    """The names, each repeat suffixed by its count so far.

    >>> unique_names(["a", "OO", "a", "a"])
    ['a', 'OO', 'a_2', 'a_3']
    """
    seen: dict[str, int] = {}
    out = []
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        out.append(name if seen[name] == 1 else f"{name}_{seen[name]}")
    return out
