"""Reading a task file's YAML: YAML 1.2 numbers, duplicate keys refused, one-line errors.

The schema itself is :mod:`pfplan.spec`; this module only turns text into plain data.
"""

from __future__ import annotations

import re
from typing import Any

import yaml

from pfplan.errors import TaskError


def show(value: Any) -> str:
    """A value as an error message quotes it: strings in quotes, at most 80 characters."""
    text = repr(value) if isinstance(value, str) else str(value)
    return text if len(text) <= 80 else text[:77] + "..."


class _TaskLoader(yaml.SafeLoader):
    """PyYAML's safe loader, with YAML 1.2 numbers and duplicate keys refused.

    PyYAML resolves plain scalars by YAML 1.1, where ``3e-3`` and ``1e3`` (no dot) are
    strings; here every float notation users write is a number (``3e-3``, ``1E+3``,
    ``.5``, ``-2.``, ``1_000.5``), and ``.inf``/``.nan`` stay as YAML 1.1 reads them (the
    schema then refuses them as not finite).
    """


_FLOAT = re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                    |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                    |[-+]?\.(?:inf|Inf|INF)
                    |\.(?:nan|NaN|NAN))$""", re.X)
_TaskLoader.yaml_implicit_resolvers = {k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:float"]
                                      for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_TaskLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False):
    seen: dict = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            hash(key)
        except TypeError:
            raise yaml.constructor.ConstructorError(None, None, "a mapping key that is not a plain value",
                                                    key_node.start_mark) from None
        if key in seen:
            raise _DuplicateKey(key, key_node.start_mark.line + 1, seen[key])
        seen[key] = key_node.start_mark.line + 1
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


class _DuplicateKey(Exception):
    def __init__(self, key, line: int, first: int):
        super().__init__(key, line, first)
        self.key, self.line, self.first = key, line, first


_TaskLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def parse_yaml(text: str):
    """Parse a task file's text with :class:`_TaskLoader`.

    Raises
    ------
    TaskError
        Not YAML (with the line), or a key repeated in one mapping (the key and both lines).
    """
    try:
        return yaml.load(text, Loader=_TaskLoader)
    except _DuplicateKey as exc:
        raise TaskError(f"line {exc.line}: key {show(exc.key)} is repeated (first at line {exc.first}); "
                        "give each key once") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "invalid syntax"
        raise TaskError(f"not a YAML file{where}: {problem}") from None
    except (ValueError, TypeError, RecursionError) as exc:  # e.g. a malformed timestamp or a deep nest
        raise TaskError(f"not a readable YAML file: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}") from None
