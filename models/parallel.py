"""Trials of a comparison in worker processes or on a Dask cluster, with the same results as in one process.

A trial depends only on what it is given: the analysis and operators, the mode, and its draw
(:func:`pfplan.trials.draw_trial` seeds it by its index, ``default_rng([seed, index])``), so
where it runs changes nothing but its wall time. :class:`TrialPool` runs a list of
``(mode, index)`` trials

* in this process (``jobs=1``);
* in ``jobs`` worker processes (:class:`concurrent.futures.ProcessPoolExecutor`): the
  campaign (analysis, operators, seed, push) is pickled once to a temporary file that each
  worker reads once; on Python 3.11 and later a worker is replaced after
  :data:`TRIALS_PER_WORKER` trials, because pydrake does not free a diagram holding a
  Python-written system (drake issues 22515, 24162: about 0.7 MB a 2-dof trial, measured), so a
  long campaign's workers would otherwise grow without bound;
* on a Dask distributed cluster (``scheduler`` = its address, ``tcp://host:8786``): the
  campaign is scattered to every worker once, and each trial is a task. The workers must
  import ``pfplan``, ``models`` and ``controllers`` (the same code: install pfplan there).

A campaign may carry its run-time store (:mod:`pfplan.run_store`: the plans made and rotation slices built at
run time, kept beside the analysis cache): each process that learned something in a trial writes it there
after the trial, here or in a worker (not on a cluster, whose workers need not share the cache directory).
What a trial decides does not depend on it.

Records come back in the order the trials were given.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import pickle
import sys
import tempfile
from dataclasses import dataclass

from pfplan.cache import pickle_without_scene, unpickle_with_scene
from pfplan.errors import DependencyError, PfplanError, UsageError
from pfplan.run_operators import Operators
from pfplan.run_store import Campaign as RunStore
from pfplan.pipeline import Analysis
from pfplan.spec import MODES
from pfplan.trials import draw_trial

#: trials a worker process runs before it is replaced (bounds pydrake's leak of each trial's diagram)
TRIALS_PER_WORKER = 200

#: the failure reason of a planner mode's trials where the task (a sweep point) has no plan
NO_PLAN = "no plan"


@dataclass(frozen=True)
class Campaign:
    """What every trial of one comparison point shares.

    Pickled without the analysis's FCL scene (FCL objects do not pickle); unpickling
    rebuilds it from the task, as the analysis cache does.
    """

    an: Analysis  #: or a models.baselines.BaselineTarget when only baselines run (no analysis)
    ops: Operators | None  #: None: no plan (the planner's modes then fail with ``no plan``)
    seed: int
    push: float = 0.0
    #: the run-time store the trials add to (:mod:`pfplan.run_store`; read into ``an`` and ``ops`` already), or None
    store: RunStore | None = None

    def __reduce__(self):
        data = pickle_without_scene((self.an, self.ops, self.seed, self.push, self.store), self.an.task)
        return (_campaign_from_bytes, (self.an.task, data))


def _campaign_from_bytes(task, data: bytes) -> Campaign:
    return Campaign(*unpickle_with_scene(data, task))


def run_trial_of(campaign: Campaign, mode: str, index: int) -> dict:
    """One trial ``index`` of ``mode`` (a planner mode or a baseline): its record."""
    from models.baselines import run_baseline_trial
    from models.runner import run_one

    draw = draw_trial(campaign.an.task, campaign.seed, index, campaign.push)
    if mode in MODES and campaign.ops is None:
        return {"trial": index, "success": False, "reason": NO_PLAN, "time": 0.0, "peak_force": 0.0, "replans": 0,
                "sim_time": 0.0, "wall_time": 0.0}
    if mode in MODES:
        rec, _ = run_one(campaign.an, campaign.ops, mode, draw)
        if campaign.store is not None:  # what this process learned in the trial, for later campaigns
            campaign.store.keep()
        return rec
    try:
        return run_baseline_trial(campaign.an, mode, draw)
    except PfplanError as exc:  # e.g. no sampled goal configuration to aim at: the trial fails, the campaign goes on
        return {"trial": index, "success": False, "reason": f"no baseline target ({exc})", "time": 0.0,
                "peak_force": 0.0, "replans": 0, "sim_time": 0.0, "wall_time": 0.0}


@functools.lru_cache(maxsize=4)
def _load(path: str) -> Campaign:
    with open(path, "rb") as f:
        return pickle.load(f)


def _run_from_file(path: str, mode: str, index: int) -> dict:
    return run_trial_of(_load(path), mode, index)


class TrialPool:
    """Where trials run: here, in ``jobs`` processes, or on the Dask cluster at ``scheduler``.

    Use as a context manager; :meth:`run` may be called several times (one per sweep point).

    Raises
    ------
    DependencyError
        ``scheduler`` given without the ``distributed`` package (``pip install 'pfplan[dask]'``).
    UsageError
        The scheduler cannot be reached.
    """

    def __init__(self, jobs: int = 1, scheduler: str | None = None):
        self.jobs, self.scheduler = int(jobs), scheduler
        self._pool = self._client = None
        self._files: list[str] = []

    def __enter__(self) -> "TrialPool":
        if self.scheduler is not None:
            try:
                from distributed import Client
            except ImportError:
                raise DependencyError("--scheduler needs Dask distributed: pip install 'pfplan[dask]'") from None
            try:
                self._client = Client(self.scheduler, timeout="10s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise UsageError(f"--scheduler: cannot reach a Dask scheduler at {self.scheduler!r} ({exc})") from None
        elif self.jobs > 1:
            from concurrent.futures import ProcessPoolExecutor

            bounded = {"max_tasks_per_child": TRIALS_PER_WORKER} if sys.version_info >= (3, 11) else {}
            self._pool = ProcessPoolExecutor(self.jobs, **bounded)
        return self

    def __exit__(self, *exc) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
        if self._client is not None:
            self._client.close()
        for path in self._files:
            try:
                os.unlink(path)
            except OSError:
                pass

    def run(self, campaign: Campaign, trials: list[tuple[str, int]], on_done=None) -> list[dict]:
        """The records of ``trials`` (``(mode, index)`` pairs), in that order; ``on_done()`` after each."""
        tick = on_done or (lambda: None)
        if self._client is not None:
            # a cluster's workers need not share this machine's cache directory: no run-time store there
            shared = self._client.scatter(dataclasses.replace(campaign, store=None), broadcast=True)
            futures = [self._client.submit(run_trial_of, shared, m, i, pure=False) for m, i in trials]
            from distributed import as_completed

            for _ in as_completed(futures):
                tick()
            return self._client.gather(futures)
        if self._pool is not None:
            fd, path = tempfile.mkstemp(prefix="pfplan-campaign-", suffix=".pickle")
            self._files.append(path)
            with os.fdopen(fd, "wb") as f:
                pickle.dump(campaign, f, protocol=pickle.HIGHEST_PROTOCOL)
            futures = [self._pool.submit(_run_from_file, path, m, i) for m, i in trials]
            out = []
            for fut in futures:
                out.append(fut.result())
                tick()
            return out
        out = []
        for m, i in trials:
            out.append(run_trial_of(campaign, m, i))
            tick()
        return out
