"""A campaign of trials for ``simulate`` and ``compare``: disturbances, faults and the trial to record.

It is :func:`models.runner.run_trials` (same draws, executor, policy and judge) with what the
command line adds (issue 12):

* ``push``: a force pulse of that many newtons on the part, at the time and in the
  direction drawn for the trial (:func:`pfplan.trials.draw_trial`), applied in the Drake
  scene (:class:`models.scene.Push`). The F/T sensor reads it, far beyond the declared
  force bounds; the executor meets observations and states outside its SOLGraph and
  replans from them;
* faults: a run that diverges is a failed trial whose reason is the fault
  (:attr:`models.trial.TrialLog.fault`), and the campaign goes on;
* ``offset_scale``: the environment offset drawn in ``±k·U``, beyond the declared
  uncertainty when k > 1 (observations the partition may call impossible);
* the trial to record: a number, or ``"first-failure"`` (the first failed trial is run
  again with the recorder; trials are deterministic given the seed; trial 0 when none
  fails).
"""

from __future__ import annotations

from models.runner import run_one
from pfplan.run_operators import Operators
from pfplan.pipeline import Analysis
from pfplan.progress import trial_bar
from pfplan.trials import draw_trial, summarise


def run_campaign(an: Analysis, ops: Operators, mode: str, trials: int, seed: int, push: float = 0.0,
                 record: str | None = None, record_trial: int | str = 0, meshcat=None, realtime: bool = False,
                 quiet: bool = False, offset_scale: float = 1.0) -> dict:
    """``trials`` trials of a plan under ``mode``; the results document of :func:`pfplan.trials.summarise`.

    With ``push`` > 0 the document has ``push`` (N) and ``pushed`` (trials whose pulse began
    before they ended) and ``recovered`` (those of them that succeeded). With ``record`` it
    has ``recorded_trial``.
    """
    records = []
    for i in trial_bar(range(trials), f"{an.task.name} {mode}", quiet):
        rec_path = record if record is not None and record_trial == i else None
        rec, _ = run_one(an, ops, mode, draw_trial(an.task, seed, i, push, offset_scale), meshcat=meshcat,
                               record=rec_path, realtime=realtime)
        records.append(rec)
    recorded = record_trial if isinstance(record_trial, int) else None
    if record is not None and record_trial == "first-failure":
        recorded = next((r["trial"] for r in records if not r["success"]), 0)
        run_one(an, ops, mode, draw_trial(an.task, seed, recorded, push, offset_scale), record=record)
    doc = summarise(an.task, mode, seed, records)
    if push > 0:
        pushed = [r for r in records if r["push"]["applied"]]
        doc["push"] = push
        doc["pushed"] = len(pushed)
        doc["recovered"] = sum(r["success"] for r in pushed)
    if record is not None:
        doc["recorded_trial"] = recorded
    if offset_scale != 1.0:
        doc["offset_scale"] = offset_scale
    return doc
