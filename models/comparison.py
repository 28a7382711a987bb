"""``pfplan compare``: every mode on the same draws, with intervals, paired tests and sweeps.

Trial k of every mode (the planner's ``damping``, ``stiffness``, ``hybrid`` and the
baselines ``position``, ``spiral``) uses the draw :func:`pfplan.trials.draw_trial` gives
trial k: the same environment offset, sensor error, start (and push). So the outcomes are
paired, and :func:`pfplan.stats.pairs` applies McNemar's exact test to them.

A **sweep** varies the task and plans afresh at each point:

* ``position=k1,k2,…``: the position uncertainty multiplied by each factor (the planner's
  ``U`` and the trials' drawn offsets alike); the planner's grid cell stays the same in
  metres (``planning.resolution`` divided by the factor, at most 1), else a larger ``U``
  would coarsen the grid past a small clearance;
* ``friction=μ1,μ2,…``: the friction coefficient set to each value (in the planner's cones
  and jam test, and in the simulated contact).

A sweep point without a plan counts every trial of the planner's modes as failed with
``no plan``; the baselines still run there.
"""

from __future__ import annotations

import dataclasses
from typing import Callable

from models.parallel import Campaign, TrialPool
from pfplan.errors import NoPlanError
from pfplan.run_operators import Operators
from pfplan.run_store import Campaign as RunStore
from pfplan.pipeline import Analysis
from pfplan.spec import MODES, Task
from pfplan.stats import pairs, row
from pfplan.trials import COMPARE_FORMAT, summarise

#: what ``--sweep`` varies
SWEEP_VARIABLES = ("position", "friction")


def swept_task(task: Task, variable: str, value: float) -> Task:
    """``task`` at one sweep point: its position uncertainty times ``value``, or its friction set to it.

    The result has no ``source``, so the analysis cache (keyed by the file) is not used for it.
    """
    if variable == "position":
        u, planning = task.uncertainty, task.planning
        scaled = tuple(float(x) * value for x in u.position)
        # the grid cell is a fraction of U: keep it in metres, so a larger U loses no small contact
        cell = dataclasses.replace(planning, resolution=min(1.0, planning.resolution / value))
        return dataclasses.replace(task, uncertainty=dataclasses.replace(u, position=scaled), planning=cell,
                                   source=None)
    if variable == "friction":
        return dataclasses.replace(task, friction=float(value), source=None)
    raise ValueError(f"sweep variable: expected one of {', '.join(SWEEP_VARIABLES)}, got {variable!r}")


def _operators(an: Analysis, operators_for: Callable) -> tuple[Operators | None, str | None]:
    try:
        return operators_for(an), None
    except NoPlanError as exc:
        return None, str(exc)


def run_comparison(task: Task, operators_for: Callable[[Analysis], Operators], modes: list[str], trials: int,
                   seed: int, push: float = 0.0, an: Analysis | None = None,
                   sweep: tuple[str, list[float]] | None = None, analyse: Callable[[Task], Analysis] | None = None,
                   jobs: int = 1, scheduler: str | None = None, on_trial: Callable[[], None] | None = None,
                   store: bool = False, resolution: float | None = None) -> dict:
    """The ``compare --json`` document.

    Parameters
    ----------
    task : the task as written.
    operators_for : ``operators_for(an) -> Operators`` (the plan file's, or planned now);
        it may raise :class:`pfplan.errors.NoPlanError`.
    modes : planner modes and baselines, in the order of the rows.
    an : the task's analysis (without a sweep); with the baselines alone, a
        :class:`models.baselines.BaselineTarget` will do (a task the planner cannot analyse).
    sweep : ``(variable, values)``, variable one of :data:`SWEEP_VARIABLES`; each point is
        analysed with ``analyse(task)`` and planned afresh (``an`` is not used).
    jobs, scheduler : where the trials run (:class:`models.parallel.TrialPool`).
    store, resolution : without a sweep, read the run-time store of ``an`` analysed at ``resolution``
        (:mod:`pfplan.run_store`) before the trials and add to it what they learn (not on a cluster).
    on_trial : called after each trial (progress).

    Returns
    -------
    dict
        ``format, task, seed, trials, modes, push, sweep, rows, pairs, no_plan``: one row per
        mode and sweep point (:func:`pfplan.stats.row`), McNemar's p-value per pair of modes
        at each sweep point, and the sweep points without a plan with the planner's reason.
    """
    if sweep is None:
        if an is None:
            raise ValueError("run_comparison: give the analysis `an` when there is no sweep")
        points = [(None, an)]
    else:
        variable, values = sweep
        points = [({variable: v}, None) for v in values]
    rows, tests, no_plan = [], [], []
    with TrialPool(jobs, scheduler) as pool:
        for point, point_an in points:
            if point_an is None:
                (variable, value), = point.items()
                point_an = analyse(swept_task(task, variable, value))
            if not any(m in MODES for m in modes):  # the baselines alone: no plan needed
                ops, reason = None, None
            elif point is None:  # the task as written: no plan is the command's error (exit 3)
                ops, reason = operators_for(point_an), None
            else:
                ops, reason = _operators(point_an, operators_for)
            if reason is not None:
                no_plan.append({"sweep": point, "reason": reason})
            kept = None
            if store and point is None and ops is not None and scheduler is None:
                kept, _ = RunStore.open(point_an, ops, resolution)
            campaign = Campaign(point_an, ops, seed, push, kept)
            todo = [(m, i) for m in modes for i in range(trials)]
            records = pool.run(campaign, todo, on_trial)
            summaries = [summarise(task, m, seed, records[k * trials:(k + 1) * trials]) for k, m in enumerate(modes)]
            rows += [row(s, point) for s in summaries]
            tests += pairs(summaries, point)
    return {"format": COMPARE_FORMAT, "task": task.name, "seed": seed, "trials": trials, "modes": list(modes),
            "push": push, "sweep": None if sweep is None else {"variable": sweep[0], "values": list(sweep[1])},
            "rows": rows, "pairs": tests, "no_plan": no_plan}
