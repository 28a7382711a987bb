"""Where the command line writes: nothing a user wrote is overwritten, nothing is half-written.

Rules (README "Outputs"):

* an output is never one of the command's inputs (the task file, ``--plan``), whatever
  the spelling of the path (links and relative paths are resolved);
* an existing file is replaced only when its *content* is of the kind written (a pfplan
  plan, a pfplan results document, a PNG, a Meshcat page), or with ``--force``;
* every file is written to a temporary file in the same folder and renamed over the
  target, so an interrupted command leaves either the old file or the new one.

The kinds are told apart by content, not by the file name's extension.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from pfplan.errors import PlanFileError
from pfplan.trials import COMPARE_FORMAT, RESULTS_FORMAT

#: kind -> what it is called in messages
KINDS = {"plan": "pfplan plan file", "results": "pfplan results file", "png": "PNG image",
         "html": "Meshcat HTML page"}

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: the results documents written by ``simulate --json`` (a dict; a list of them from an earlier ``compare``)
RESULTS_KEYS = frozenset({"task", "mode", "trials", "successes", "runs"})
#: the ``format`` of results documents: ``simulate --json`` and ``compare --json``
RESULTS_FORMATS = (RESULTS_FORMAT, COMPARE_FORMAT)


def _is_results(doc) -> bool:
    if isinstance(doc, dict):
        return doc.get("format") in RESULTS_FORMATS or RESULTS_KEYS <= set(doc)
    if isinstance(doc, list):
        return bool(doc) and all(_is_results(d) and isinstance(d, dict) for d in doc)
    return False


def is_kind(path: str | Path, kind: str) -> bool:
    """Whether the existing file ``path`` holds content of ``kind`` (see :data:`KINDS`)."""
    path = Path(path)
    try:
        if kind == "png":
            with path.open("rb") as f:
                return f.read(8) == PNG_MAGIC
        if kind == "html":
            with path.open("rb") as f:
                head = f.read(4096).decode("utf-8", "replace").lower()
            return "<html" in head and "meshcat" in head
        if kind in ("plan", "results"):
            if path.stat().st_size > 512 * 2**20:
                return False
            doc = json.loads(path.read_text())
            if kind == "plan":
                return isinstance(doc, dict) and doc.get("format") == "pfplan.plan/1"
            return _is_results(doc)
    except (OSError, ValueError, UnicodeDecodeError):
        return False
    raise ValueError(f"unknown output kind {kind!r}; kinds: {', '.join(KINDS)}")


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def guard_output(path: str | Path, kind: str, flag: str, inputs: tuple = (), force: bool = False) -> Path:
    """Check, before any work, that ``path`` may be written with content of ``kind``.

    Parameters
    ----------
    path : the output path given by the user.
    kind : one of :data:`KINDS`.
    flag : the option that named it (for the message), e.g. ``"--json"``.
    inputs : paths the same command reads (task file, plan file); never written over,
        even with ``force``.
    force : replace an existing file of another kind.

    Raises
    ------
    PlanFileError
        ``path`` is an input, an existing file of another kind (without ``force``), a
        folder, or its folder is missing.
    """
    out = Path(path)
    for other in inputs:
        if other is not None and (_same_file(out, Path(other)) or out.resolve() == Path(other).resolve()):
            raise PlanFileError(f"{flag}: {out} is also an input of this command; refusing to write over it")
    if out.is_dir():
        raise PlanFileError(f"{flag}: {out} is a folder; give a file name")
    if not out.parent.exists():
        raise PlanFileError(f"{flag}: folder {out.parent} does not exist")
    if out.exists() and not force and not is_kind(out, kind):
        raise PlanFileError(f"{flag}: {out} exists and is not a {KINDS[kind]}; refusing to overwrite it "
                            "(--force replaces it)")
    return out


def atomic_write(path: str | Path, data: str | bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename.

    The new file keeps the permissions of the file it replaces (or the umask's default).
    """
    path = Path(path)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(raw)
            f.flush()
            os.fsync(f.fileno())
        try:
            mode = path.stat().st_mode & 0o777
        except OSError:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path
