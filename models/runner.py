"""Plans executed in Drake: the executor as a controller's policy, judging, Monte Carlo trials.

A trial (DESIGN.md §7) draws its errors with :func:`pfplan.trials.draw_trial`, runs the
executor (:class:`pfplan.executor.Executor`) as the policy of a controller on the Drake
scene, and is judged twice: the executor must recognise a goal state from sensing, and
the simulator's true contacts must confirm it (touching every goal part). The
baselines of ``pfplan compare`` are in :mod:`models.baselines`. The verbs are in
:mod:`pfplan.cli_simulate`.
"""

from __future__ import annotations

import sys

import numpy as np

from controllers.command import Command
from models.scene import Push
from models.trial import TrialLog, run_trial
from pfplan.errors import PlanFileError
from pfplan.executor import Executor
from pfplan.outcomes import Outcome
from pfplan.pipeline import Analysis, solve
from pfplan.plan_model import Plan
from pfplan.run_operators import Operators
from pfplan.spec import Task
from pfplan.trials import PUSH_DURATION, TrialDraw, draw_trial, summarise

class ExecutorPolicy:
    """Adapter: the pure executor as a ``policy(t, q, f) -> Command`` for the controllers, which
    call it every :data:`controllers.base.DECISION_PERIOD`."""

    def __init__(self, executor: Executor):
        self.ex = executor
        self._cmd = Command.stop()
        self.goal_time: float | None = None

    def __call__(self, t: float, q: np.ndarray, f: np.ndarray) -> Command:
        d = self.ex.decide(t, q, f)
        last = self._cmd
        if d.outcome is not None:
            if d.outcome == Outcome.SUCCESS and self.goal_time is None:
                self.goal_time = t
            mode, spec = "stop", None
        elif d.spec is not None:
            mode, spec = self.ex.mode, d.spec
        elif d.state is None:  # nothing identified yet: stand still
            mode, spec = "stop", None
        else:  # keep applying the last command (a goal state holding before success)
            mode, spec = last.mode, last.spec
        # the same command as the last is the last (the controller then knows it is unchanged)
        if not (mode == last.mode and spec == last.spec and d.state == last.state and d.outcome == last.outcome):
            self._cmd = Command(mode, spec, state=d.state, outcome=d.outcome)
        return self._cmd


def judge(task: Task, log: TrialLog, outcome: Outcome | None) -> tuple[bool, Outcome | None]:
    """Success only when the executor saw a goal state and the true contacts confirm it."""
    from pfplan.goals import region_holds

    goal = set(task.goal.contacts)
    if outcome == Outcome.SUCCESS:
        in_region = len(log.q) > 0 and region_holds(task, log.q[-1], log.offset_W)
        if goal <= set(log.contacts) and in_region:
            return True, None
        return False, Outcome.GOAL_NOT_CONFIRMED
    return False, outcome or Outcome.TIMEOUT


def push_of(draw: TrialDraw) -> Push | None:
    """The pulse of a trial's draw, or ``None`` without one."""
    if draw.push_newtons <= 0:
        return None
    return Push(newtons=draw.push_newtons, start=draw.push_time, duration=PUSH_DURATION,
                direction_W=draw.push_direction_W)


def run_one(an: Analysis, ops: Operators, mode: str, draw: TrialDraw, meshcat=None, record=None,
            realtime: bool = False, record_desired: bool = False) -> tuple[dict, TrialLog]:
    """One trial of the plan under one control mode, with the draw's push if it has one; a
    run that diverges is a failed trial whose reason is the fault. ``record_desired``: see
    :func:`models.trial.run_trial`."""
    task = an.task
    ex = Executor(an, ops.copy(), mode)
    policy = ExecutorPolicy(ex)
    log = run_trial(task, policy, mode, draw.q0, offset_W=draw.offset_W, X_WE=draw.X_WE, ft_bias=draw.ft_bias,
                    ft_noise_std=draw.ft_noise_std, rng=draw.noise_rng(),
                    meshcat=meshcat, record=record, state_names=an.partition.names, realtime=realtime,
                    push=push_of(draw), record_desired=record_desired)
    if log.fault is not None:
        ok, reason = False, log.fault.split(" at t = ")[0]
    else:
        ok, reason = judge(task, log, ex.outcome)
    rec = {"trial": draw.index, "success": ok, "reason": reason,
           "time": policy.goal_time if ok else log.sim_time, "peak_force": log.peak_force,
           "replans": ex.replans, "loop_escapes": len(ex.escapes), "sim_time": log.sim_time,
           "wall_time": log.wall_time,
           "states": [s for _, s in ex.sequence], "contacts": log.contacts,
           "offset": draw.offset.tolist(), "start": draw.q0.tolist()}
    if log.fault is not None:
        rec["fault"] = log.fault
    if draw.push_newtons > 0:
        rec["push"] = {"newtons": draw.push_newtons, "time": draw.push_time,
                       "direction_W": draw.push_direction_W.tolist(), "applied": log.push_applied}
    return rec, log


def run_trials(an: Analysis, ops: Operators, mode: str, trials: int, seed: int, record: str | None = None,
               meshcat=None, realtime: bool = False, progress: bool = True) -> dict:
    """``trials`` trials of a plan; the results document of :func:`pfplan.trials.summarise`."""
    from tqdm import tqdm

    records = []
    bar = tqdm(range(trials), desc=f"{an.task.name} {mode}", unit="trial", disable=not progress,
               file=sys.stderr, leave=False)
    for i in bar:
        rec, _ = run_one(an, ops, mode, draw_trial(an.task, seed, i), meshcat=meshcat,
                         record=record if i == 0 else None, realtime=realtime)
        records.append(rec)
        bar.set_postfix(ok=sum(r["success"] for r in records))
    return summarise(an.task, mode, seed, records)


def operators_for(an: Analysis, plan: Plan | None, plan_path: str | None = None) -> Operators:
    """The operators to execute: those of a plan read from ``plan_path``, or planned now.

    Raises
    ------
    PlanFileError
        The plan has operators for states that are not PF-states of the analysis.
    """
    if plan is None:
        return Operators.from_solution(an, solve(an))
    unknown = sorted(set(plan.solution.operators) - set(an.partition.names))
    if unknown:
        raise PlanFileError(f"--plan: states {unknown} of {plan_path} are not PF-states of this task")
    return Operators.from_plan(an, plan)

