"""A campaign of trials for ``simulate`` and ``compare``: disturbances, faults and the trial to record.

It is :func:`models.run.run_trials` (same draws, executor, policy and judge) with what the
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

import numpy as np

from models.run import ExecutorPolicy, judge
from models.scene import Push
from models.trial import TrialLog, run_trial
from pfplan.executor import Executor, Operators
from pfplan.pipeline import Analysis
from pfplan.progress import trial_bar
from pfplan.trials import PUSH_DURATION, TrialDraw, draw_trial, summarise


def push_of(draw: TrialDraw) -> Push | None:
    """The pulse of a trial's draw, or ``None`` without one."""
    if draw.push_newtons <= 0:
        return None
    return Push(newtons=draw.push_newtons, start=draw.push_time, duration=PUSH_DURATION,
                direction_W=draw.push_direction_W)


def run_disturbed(an: Analysis, ops: Operators, mode: str, draw: TrialDraw, meshcat=None, record=None,
                  realtime: bool = False) -> tuple[dict, TrialLog]:
    """One trial, as :func:`models.run.run_one`, with the draw's push and faults as reasons."""
    task = an.task
    ex = Executor(an, ops.copy(), mode)
    policy = ExecutorPolicy(ex)
    log = run_trial(task, policy, mode, draw.q0, offset_W=draw.offset_W, ft_bias=draw.ft_bias,
                    ft_noise_std=draw.ft_noise_std, rng=np.random.default_rng([draw.index, 7]),
                    meshcat=meshcat, record=record, state_names=an.partition.names, realtime=realtime,
                    push=push_of(draw))
    if log.fault is not None:
        ok, reason = False, log.fault.split(" at t = ")[0]
    else:
        ok, reason = judge(task, log, ex.outcome)
    rec = {"trial": draw.index, "success": ok, "reason": reason,
           "time": policy.goal_time if ok else log.sim_time, "peak_force": log.peak_force,
           "replans": ex.replans, "sim_time": log.sim_time, "wall_time": log.wall_time,
           "states": [s for _, s in ex.sequence], "contacts": log.contacts,
           "offset": draw.offset.tolist(), "start": draw.q0.tolist()}
    if log.fault is not None:
        rec["fault"] = log.fault
    if draw.push_newtons > 0:
        rec["push"] = {"newtons": draw.push_newtons, "time": draw.push_time,
                       "direction_W": draw.push_direction_W.tolist(), "applied": log.push_applied}
    return rec, log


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
        rec, _ = run_disturbed(an, ops, mode, draw_trial(an.task, seed, i, push, offset_scale), meshcat=meshcat,
                               record=rec_path, realtime=realtime)
        records.append(rec)
    recorded = record_trial if isinstance(record_trial, int) else None
    if record is not None and record_trial == "first-failure":
        recorded = next((r["trial"] for r in records if not r["success"]), 0)
        run_disturbed(an, ops, mode, draw_trial(an.task, seed, recorded, push, offset_scale), record=record)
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
