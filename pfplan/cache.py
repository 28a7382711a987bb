"""The analysis cache: a task's analysis (contact space, partition, CGraph, transitions) kept on disk.

:func:`analyse_cached` returns what :func:`pfplan.pipeline.analyse` returns, reading it
from the cache when an entry for the same key exists. The key is the SHA-256 of

* the task file's bytes and the bytes of every mesh file it names,
* the effective resolution (the flag's, or the task's ``planning.resolution``),
* the source of every ``pfplan`` module the analysis imports (:func:`analysis_modules`: the
  import closure of :mod:`pfplan.pipeline`, so a change to the planner invalidates the cache and
  one to the executor, the command line or the reports does not) and the versions of Python,
  numpy, scipy, networkx and python-fcl.

Where: ``$PFPLAN_CACHE`` if set, else ``$XDG_CACHE_HOME/pfplan``, else ``~/.cache/pfplan``;
one file ``<key>.pickle`` per entry. An entry is a header line (format, key, SHA-256 of
the payload) and a pickle; one whose header, checksum or unpickling fails is reported
(``CacheNote``), deleted and rebuilt. Entries are written atomically, so two processes
analysing the same task at once do no harm. The least recently used entries beyond
:data:`MAX_ENTRIES` entries or :data:`MAX_BYTES` bytes are deleted as new ones are written;
``make clean-cache`` (or ``rm -rf ~/.cache/pfplan``) empties it.

The task object itself is not stored: on loading, the caller's :class:`~pfplan.spec.Task`
(same bytes, possibly another path) is put back in its place, and the FCL scene, which
does not pickle, is rebuilt from it.
"""

from __future__ import annotations

import ast
import hashlib
import io
import os
import pickle
import sys
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Callable

from pfplan.spec import Task

FORMAT = b"pfplan.analysis-cache/1"
_PACKAGE = Path(__file__).resolve().parent


def cache_dir() -> Path:
    """The folder of the cache (see the module docstring); not created here."""
    env = os.environ.get("PFPLAN_CACHE")
    if env:
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg).expanduser() if xdg else Path.home() / ".cache") / "pfplan"


def analysis_modules(root: Path = _PACKAGE, start: str = "pipeline") -> list[Path]:
    """The source files of package ``root`` that module ``start`` imports, directly or through others.

    Every ``import``/``from ... import`` of the package is followed, those inside functions
    included, and a package's ``__init__`` with each of its modules; ``from pkg import name``
    counts ``pkg.name`` when that is a module. Sorted by path.
    """
    name = root.name

    def source(module: str) -> Path | None:
        p = root.joinpath(*module.split(".")[1:])
        for f in (p / "__init__.py", p.with_suffix(".py")):
            if f.is_file():
                return f
        return None

    seen: set[Path] = set()
    todo = [f"{name}.{start}"]
    while todo:
        module = todo.pop()
        f = source(module)
        if f is None or f in seen:
            continue
        seen.add(f)
        parts = module.split(".")
        todo += [".".join(parts[:i]) for i in range(1, len(parts))]
        for node in ast.walk(ast.parse(f.read_bytes())):
            if isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").split(".")[0] == name:
                todo += [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                todo += [a.name for a in node.names if a.name.split(".")[0] == name]
    return sorted(seen)


@lru_cache(maxsize=1)
def code_version() -> str:
    """SHA-256 over the analysis's source files (:func:`analysis_modules`) and the numeric libraries' versions."""
    h = hashlib.sha256()
    for path in analysis_modules():
        h.update(str(path.relative_to(_PACKAGE)).encode() + b"\0" + path.read_bytes() + b"\0")
    import fcl
    import networkx
    import numpy
    import scipy

    versions = [sys.version, numpy.__version__, scipy.__version__, networkx.__version__,
                getattr(fcl, "__version__", "?")]
    h.update("|".join(versions).encode())
    return h.hexdigest()


def cache_key(task: Task, resolution: float | None) -> str | None:
    """The key of a task's analysis, or ``None`` when the task was not read from a file."""
    if not task.source:
        return None
    h = hashlib.sha256(FORMAT + b"\0")
    try:
        h.update(Path(task.source).read_bytes())
        for part in (task.moving, *task.environment):
            if part.file:
                h.update(b"\0mesh\0" + Path(part.file).read_bytes())
    except OSError:
        return None
    res = resolution if resolution is not None else task.planning.resolution
    h.update(f"\0resolution={float(res)!r}\0".encode())
    h.update(code_version().encode())
    return h.hexdigest()


@dataclass(frozen=True)
class CacheNote:
    """What the cache did for one call (for a line of output)."""

    status: str  #: "hit", "miss", "rebuilt" (a bad entry was replaced), "off"
    path: Path | None = None
    reason: str | None = None  #: why an entry was rebuilt


class _Pickler(pickle.Pickler):
    def __init__(self, file, task):
        super().__init__(file, protocol=pickle.HIGHEST_PROTOCOL)
        self._task = task

    def persistent_id(self, obj):
        from pfplan.fcl_scene import Scene

        if obj is self._task:
            return "task"
        if isinstance(obj, Scene):
            return "scene"
        return None


class _Unpickler(pickle.Unpickler):
    def __init__(self, file, task):
        super().__init__(file)
        self._task = task
        self._scene = None

    def persistent_load(self, pid):
        if pid == "task":
            return self._task
        if pid == "scene":
            from pfplan.fcl_scene import Scene

            if self._scene is None:
                self._scene = Scene.from_task(self._task)
            return self._scene
        raise pickle.UnpicklingError(f"unknown persistent id {pid!r}")


def pickle_without_scene(obj, task: Task) -> bytes:
    """``obj`` (an analysis, or a tuple holding one) pickled with ``task`` and the FCL scene
    left out: FCL objects do not pickle; :func:`unpickle_with_scene` rebuilds the scene."""
    buf = io.BytesIO()
    _Pickler(buf, task).dump(obj)
    return buf.getvalue()


def unpickle_with_scene(data: bytes, task: Task):
    """The object of :func:`pickle_without_scene`, ``task`` put back and the scene rebuilt from it."""
    return _Unpickler(io.BytesIO(data), task).load()


def dumps(an, task: Task, key: str) -> bytes:
    """An entry's bytes: header line, then the pickled analysis (``task`` left out)."""
    payload = pickle_without_scene(an, task)
    header = b" ".join([FORMAT, key.encode(), hashlib.sha256(payload).hexdigest().encode()]) + b"\n"
    return header + payload


def loads(data: bytes, task: Task, key: str):
    """The analysis of an entry's bytes.

    Raises
    ------
    ValueError
        The entry is not of this format, belongs to another key, or is corrupt.
    """
    head, sep, payload = data.partition(b"\n")
    parts = head.split(b" ")
    if not sep or len(parts) != 3 or parts[0] != FORMAT:
        raise ValueError("not a pfplan cache entry")
    if parts[1].decode(errors="replace") != key:
        raise ValueError("the entry belongs to another task or code version")
    if hashlib.sha256(payload).hexdigest().encode() != parts[2]:
        raise ValueError("checksum mismatch (truncated or corrupt)")
    try:
        an = unpickle_with_scene(payload, task)
    except Exception as exc:  # any unpickling failure means: rebuild
        raise ValueError(f"cannot unpickle ({type(exc).__name__})") from None
    from pfplan.pipeline import Analysis

    if not isinstance(an, Analysis) or an.task is not task:
        raise ValueError("the entry does not hold an analysis of this task")
    return an


#: the cache keeps at most this many entries and this many bytes (the least recently used go first)
MAX_ENTRIES = 64
MAX_BYTES = 2 * 2**30


def prune(folder: Path, keep: Path | None = None, max_entries: int = MAX_ENTRIES, max_bytes: int = MAX_BYTES) -> list:
    """Delete the least recently used entries of ``folder`` beyond the limits; return what was deleted.

    Entries are ranked by access or modification time, whichever is later; ``keep`` is never deleted.
    """
    entries = []
    for p in folder.glob("*.pickle"):
        try:
            st = p.stat()
        except OSError:
            continue
        entries.append((max(st.st_atime, st.st_mtime), st.st_size, p))
    entries.sort(reverse=True)
    total, gone = 0, []
    for k, (_, size, p) in enumerate(entries):
        total += size
        if p != keep and (k >= max_entries or total > max_bytes):
            try:
                p.unlink()
                gone.append(p)
            except OSError:
                pass
    return gone


def analyse_cached(task: Task, resolution: float | None = None, use_cache: bool = True,
                   on_stage: Callable[[str], None] | None = None):
    """:func:`pfplan.pipeline.analyse`, through the cache.

    Returns
    -------
    (Analysis, CacheNote)
        The analysis (its ``timings`` are those of the run that built it, plus
        ``cache_load`` on a hit) and what the cache did.

    Raises
    ------
    Whatever :func:`pfplan.pipeline.analyse` raises. A cache that cannot be read or
    written is not an error: the analysis is then built and not stored.
    """
    import time

    from pfplan.outputs import atomic_write
    from pfplan.pipeline import analyse, check_supported

    check_supported(task, resolution)
    key = cache_key(task, resolution) if use_cache else None
    if key is None:
        return analyse(task, resolution, on_stage=on_stage), CacheNote("off")
    path = cache_dir() / f"{key}.pickle"
    reason = None
    t0 = time.perf_counter()
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        data = None
    except OSError as exc:
        data, reason = None, f"unreadable ({exc.strerror or exc})"
    if data is not None:
        try:
            an = loads(data, task, key)
            an.timings = dict(an.timings, cache_load=time.perf_counter() - t0)
            return an, CacheNote("hit", path)
        except ValueError as exc:
            reason = str(exc)
            try:
                path.unlink()
            except OSError:
                pass
    an = analyse(task, resolution, on_stage=on_stage)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, dumps(an, task, key))
        prune(path.parent, keep=path)
    except OSError as exc:
        return an, CacheNote("off", path, f"cannot write the cache ({exc.strerror or exc})")
    return an, CacheNote("rebuilt" if reason else "miss", path, reason)
