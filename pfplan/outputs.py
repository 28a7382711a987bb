"""Where the command line writes: never over a file that is not of the kind it writes."""

from __future__ import annotations

from pathlib import Path

from pfplan.errors import PlanFileError


def guard_output(path: str | Path, suffixes: tuple[str, ...], flag: str) -> Path:
    """Check that ``path`` may be written: a new file, or one with one of ``suffixes``.

    Raises
    ------
    PlanFileError
        The file exists with another suffix (it could be the user's), or its folder is missing.
    """
    out = Path(path)
    if out.exists() and out.suffix.lower() not in suffixes:
        raise PlanFileError(f"{flag}: {out} exists and is not a {'/'.join(suffixes)} file; refusing to overwrite it")
    if not out.parent.exists():
        raise PlanFileError(f"{flag}: folder {out.parent} does not exist")
    return out
