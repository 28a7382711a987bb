"""What a campaign learns at run time, kept beside the analysis cache for later campaigns (issue 11, item 7).

A six-dof executor spends most of a cold campaign's time on two things no trial changes: the plans it makes
at run time (:class:`~pfplan.run_operators.ReplanMemo`: a state outside the plan, a loop's escape; each a
deterministic function of the analysis, the state and the directions forbidden) and the rotation slices its
labels ask for that the analysis did not build (:class:`~pfplan.on_demand.rotation_slices.RotationSlices`: a
slice is a function of its lattice index); and each process's first trial the turn guard's range
(:func:`pfplan.six_dof_turns.six_dof_turn_range`: about 50 slices built by bisection, a function of the
analysis). All are kept per process already; this module keeps them on disk,
so the next campaign (another mode, another process) reads them instead of making them again:

* :func:`load` puts a store's plans into the operators' memo, its slices into the analysis's slice set and its
  turn range where :func:`~pfplan.six_dof_turns.six_dof_turn_range` looks (each only where none is kept yet),
  and returns what it held;
* :func:`save` writes the union of the store and what the campaign kept (atomically: a reader sees the old
  store or the new one; two campaigns saving at once keep one's additions, never a mixture).

The store is ``<key>.run-<code>.pickle`` in :func:`pfplan.cache.cache_dir`, ``key`` the analysis's cache key
(:func:`pfplan.cache.cache_key`: the task, the resolution, the analysis's code) and ``code`` the SHA-256 of
the source of :mod:`pfplan.run_operators` and :mod:`pfplan.six_dof_turns` and every ``pfplan`` module they import
(the planner, the control specs, the slices), so a store is read only with the analysis and the code it was made with; one that cannot be read is
ignored and written afresh. Decisions are those of a campaign that made everything itself: a plan or a slice
read is the one the same call would make (``tests/test_run_store.py``; ``bench/records_equal_6dof.py``).
"""

from __future__ import annotations

import hashlib
import pickle
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from pfplan.cache import analysis_modules, cache_dir, cache_key
from pfplan.pipeline import Analysis
from pfplan.run_operators import Operators
from pfplan.six_dof_turns import keep_turn_range, kept_turn_range

FORMAT = b"pfplan.run-store/3"
#: what a store holds
CONTENT = ("replans", "slices", "turn_range")


@lru_cache(maxsize=1)
def run_code_version() -> str:
    """SHA-256 over the source of :mod:`pfplan.run_operators`, :mod:`pfplan.six_dof_turns` and their ``pfplan``
    import closure."""
    h = hashlib.sha256()
    root = Path(__file__).resolve().parent
    for path in sorted(set(analysis_modules(start="run_operators")) | set(analysis_modules(start="six_dof_turns"))):
        h.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def store_path(an: Analysis, resolution: float | None = None) -> Path | None:
    """Where the store of ``an`` (analysed at ``resolution``) lives; ``None`` when the task has no cache key."""
    key = cache_key(an.task, resolution)
    if key is None:
        return None
    return cache_dir() / f"{key}.run-{run_code_version()[:16]}.pickle"


@dataclass(frozen=True)
class StoreNote:
    """What :func:`load` or :func:`save` did."""

    replans: int  #: run-time plans in the store (read, or written)
    slices: int  #: rotation slices in the store
    status: str  #: "read", "none" (no store yet), "ignored: <why>", "written", "unchanged", "not written: <why>"


def _slices(an: Analysis):
    return getattr(an.cs, "slices", None)


def _read(path: Path) -> tuple[dict, str]:
    """The store's content ``{"replans": ..., "slices": ..., "turn_range": ... or None}`` and a status."""
    empty = {"replans": {}, "slices": {}, "turn_range": None}
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return empty, "none"
    except OSError as exc:
        return empty, f"ignored: unreadable ({exc.strerror or exc})"
    head, sep, payload = data.partition(b"\n")
    parts = head.split(b" ")
    if not sep or len(parts) != 2 or parts[0] != FORMAT or hashlib.sha256(payload).hexdigest().encode() != parts[1]:
        return empty, "ignored: not a store, or corrupt"
    try:
        content = pickle.loads(payload)
    except Exception as exc:  # any unpickling failure: ignore the store
        return empty, f"ignored: cannot unpickle ({type(exc).__name__})"
    if not isinstance(content, dict) or set(content) != set(CONTENT):
        return empty, "ignored: not a store"
    return content, "read"


def load(an: Analysis, ops: Operators, path: Path | None) -> StoreNote:
    """Put the store at ``path`` (:func:`store_path`) into ``ops.plan_memo``, ``an``'s rotation slices and its turn
    range."""
    if path is None:
        return StoreNote(0, 0, "none")
    content, status = _read(path)
    ops.plan_memo.absorb(content["replans"])
    slices = _slices(an)
    if slices is not None:
        for k, found in content["slices"].items():
            slices.absorb(k, found)
    if content["turn_range"] is not None:
        keep_turn_range(an, content["turn_range"])
    return StoreNote(len(content["replans"]), len(content["slices"]), status)


def save(an: Analysis, ops: Operators, path: Path | None, analysed: set | None = None) -> StoreNote:
    """Write to ``path`` the store's content with the plans of ``ops.plan_memo`` and ``an``'s rotation slices
    added, but those in ``analysed`` (lattice indices: the slices the cached analysis holds itself)."""
    from pfplan.outputs import atomic_write

    if path is None:
        return StoreNote(0, 0, "not written: no cache key")
    content, _ = _read(path)
    replans, kept = dict(content["replans"]), dict(content["slices"])
    turn_range = content["turn_range"] if content["turn_range"] is not None else kept_turn_range(an)
    n0 = (len(replans), len(kept), content["turn_range"] is not None)
    for key, found in ops.plan_memo.entries().items():
        replans.setdefault(key, found)
    slices = _slices(an)
    if slices is not None:
        for k in slices.slices:
            if k not in kept and (analysed is None or k not in analysed):
                kept[k] = slices.export(k)
    if (len(replans), len(kept), turn_range is not None) == n0:
        return StoreNote(len(replans), len(kept), "unchanged")
    payload = pickle.dumps({"replans": replans, "slices": kept, "turn_range": turn_range},
                           protocol=pickle.HIGHEST_PROTOCOL)
    header = b" ".join([FORMAT, hashlib.sha256(payload).hexdigest().encode()]) + b"\n"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, header + payload)
    except OSError as exc:
        return StoreNote(len(replans), len(kept), f"not written: {exc.strerror or exc}")
    return StoreNote(len(replans), len(kept), "written")


def analysed_slices(an: Analysis) -> set:
    """The lattice indices of the slices ``an`` holds now (call before a campaign: those are the analysis's)."""
    slices = _slices(an)
    return set() if slices is None else set(slices.slices)


@dataclass
class Campaign:
    """The store of one campaign: :meth:`open` before its trials, :meth:`close` after (the path and the slices the
    analysis held before the store's were added are kept here, so a caller cannot take them in the wrong order).
    A campaign whose trials run in worker processes (``pfplan compare``) is pickled with its store, and each
    worker calls :meth:`keep` after a trial: it writes only when the worker has learned something since."""

    an: Analysis
    ops: Operators
    path: Path | None
    analysed: set
    written: tuple = (0, 0, False)  #: (plans kept, slices held, a turn range) when the store was last read or written

    @classmethod
    def open(cls, an: Analysis, ops: Operators, resolution: float | None = None) -> tuple["Campaign", StoreNote]:
        """The campaign's store of ``an`` (analysed at ``resolution``) read into ``ops`` and ``an``, and what it held."""
        path = store_path(an, resolution)
        campaign = cls(an, ops, path, analysed_slices(an))
        note = load(an, ops, path)
        campaign.written = campaign._held()
        return campaign, note

    def _held(self) -> tuple:
        slices = _slices(self.an)
        return (len(self.ops.plan_memo), 0 if slices is None else len(slices.slices),
                kept_turn_range(self.an) is not None)

    def close(self) -> StoreNote:
        """Write what the campaign added (:func:`save`)."""
        self.written = self._held()
        return save(self.an, self.ops, self.path, self.analysed)

    def keep(self) -> StoreNote | None:
        """:meth:`close` if a plan or a slice was added since the store was last read or written here, else
        ``None`` (no file read)."""
        return self.close() if self._held() != self.written else None
