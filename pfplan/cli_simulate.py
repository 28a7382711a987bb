"""The ``simulate`` and ``compare`` verbs (DESIGN.md §10): cheap checks, trials in Drake, a table.

Each verb checks its flags and outputs, reads the task and the plan file
(:func:`pfplan.plan_io.read_plan`), analyses, runs the trials of
:mod:`models.campaign` and :mod:`models.runner`, and prints. The Drake side is imported
inside the verbs, so this module imports without pydrake.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from pfplan.cli import analysis_for, note
from pfplan.errors import DependencyError, UnsupportedTaskError, UsageError
from pfplan.outputs import atomic_write, guard_output
from pfplan.plan_io import plan_resolution, read_plan
from pfplan.report import results_table
from pfplan.spec import MODES, load_task
from pfplan.trials import RESULTS_FORMAT


def _drake(verb: str):
    """The trial runner and campaign modules, or a :class:`DependencyError` without Drake."""
    try:
        import models.campaign
        import models.runner
    except ImportError as exc:
        raise DependencyError(f"{verb} needs the Drake side (models/): {exc}") from None
    return models.runner, models.campaign


def _task_and_operators(args, runner):
    """The task, its analysis, the operators to execute and the resolution analysed at (the plan's)."""
    task = load_task(args.task)
    plan = read_plan(args.plan, task) if args.plan else None
    resolution = plan_resolution(task, plan)
    an = analysis_for(args, task, resolution)
    return task, an, _explained(an, lambda: runner.operators_for(an, plan, args.plan)), resolution


def _explained(an, make):
    """``make()``, its :class:`NoPlanError` given the reason :func:`pfplan.diagnostics.no_plan_message` finds
    (as ``pfplan plan`` gives it)."""
    from pfplan.errors import NoPlanError

    try:
        return make()
    except NoPlanError as exc:
        from pfplan.diagnostics import no_plan_message

        text = no_plan_message(an, exc)
        if text != str(exc):
            raise type(exc)(text) from None
        raise


def _write_results(path: str, results: dict | list[dict]) -> None:
    if isinstance(results, dict):
        doc: dict | list = {"format": RESULTS_FORMAT, **results}
    else:
        doc = [{"format": RESULTS_FORMAT, **r} for r in results]
    atomic_write(path, json.dumps(doc, indent=1) + "\n")
    print(f"results written to {path}")


def _guard_outputs(args, flag: str, kind: str) -> None:
    """Check ``--json`` and the other output ``--<flag>`` (of ``kind``) before any work,
    and that they are two files."""
    inputs = (args.task, args.plan)
    other = getattr(args, flag)
    if args.json:
        guard_output(args.json, "results", "--json", inputs, args.force)
    if other:
        guard_output(other, kind, f"--{flag}", inputs, args.force)
        if args.json and Path(args.json).resolve() == Path(other).resolve():
            raise UsageError(f"--{flag}: {other} is also the --json file; give two names")


def simulate(args) -> int:
    """``pfplan simulate``: cheap checks first (flags, outputs, task, plan file), then the work."""
    runner, campaign = _drake("simulate")
    _guard_outputs(args, "record", "html")
    if isinstance(args.record_trial, int) and args.record_trial >= args.trials:
        raise UsageError(f"--record-trial: expected a trial number below --trials {args.trials}, got "
                         f"{args.record_trial}")
    _, an, ops, resolution = _task_and_operators(args, runner)
    store = None
    if not getattr(args, "no_cache", False):  # the run-time plans and slices of earlier campaigns (pfplan.run_store)
        from pfplan import run_store

        store, _ = run_store.Campaign.open(an, ops, resolution)
    meshcat = None
    if args.meshcat:
        from pydrake.geometry import Meshcat, MeshcatParams

        meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
        print(f"Meshcat: {meshcat.web_url()} (running in real time)", flush=True)
        _wait_for_viewer(meshcat)
    res = campaign.run_campaign(an, ops, args.mode, args.trials, args.seed, push=args.push, record=args.record,
                                record_trial=args.record_trial, meshcat=meshcat, realtime=args.meshcat,
                                quiet=args.quiet, offset_scale=args.offset_scale)
    if store is not None:
        store.close()
    print(results_table([res]))
    if args.push > 0:
        print(f"push {args.push:g} N: began before the end in {res['pushed']} of {res['trials']} trials; "
              f"{res['recovered']} of those reached the goal")
    for r in [r for r in res["runs"] if r.get("fault")][:5]:
        print(f"trial {r['trial']}: {r['fault']}")
    if args.record:
        print(f"replay of trial {res['recorded_trial']} written to {args.record} (open it in a browser; works offline)")
    if args.json:
        _write_results(args.json, res)
    if meshcat is not None and _interactive():
        print("the view stays up until Ctrl-C", flush=True)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            note(args, "stopped")
    return 0


def compare(args) -> int:
    """``pfplan compare``: every mode and baseline on the same draws, intervals and paired tests."""
    runner, _ = _drake("compare")
    import models.comparison as comparison
    from pfplan.progress import enabled
    from pfplan.report import comparison_table

    if args.sweep is not None and args.plan:
        raise UsageError(f"--sweep: each sweep point is planned afresh, so --plan {args.plan} cannot be used with it; "
                         "drop one of them")
    _guard_outputs(args, "figure", "png")
    task = load_task(args.task)
    plan = read_plan(args.plan, task) if args.plan else None
    # a sweep analyses each point afresh (the task as written included), else the cached analysis
    an = None
    if args.sweep is None:
        try:
            an = analysis_for(args, task, plan_resolution(task, plan))
        except UnsupportedTaskError as exc:
            # the baselines need no plan: on a task the planner cannot analyse they run alone
            if any(m in MODES for m in args.modes) or plan is not None:
                raise UnsupportedTaskError(f"{exc}; --modes position,spiral runs the baselines alone") from None
            from models.baselines import BaselineTarget

            an = BaselineTarget.of(task)
            note(args, f"note: {task.name} is not analysed ({exc}); the baselines run on its geometry alone")

    def operators(point_an):
        return _explained(point_an, lambda: runner.operators_for(point_an, plan if point_an is an else None, args.plan))

    points = 1 if args.sweep is None else len(args.sweep[1])
    bar = None
    if enabled(args.quiet):
        from tqdm import tqdm

        bar = tqdm(total=points * len(args.modes) * args.trials, desc=f"{task.name} compare", unit="trial",
                   file=sys.stderr, leave=False)
    try:
        doc = comparison.run_comparison(task, operators, args.modes, args.trials, args.seed, push=args.push,
                                        an=an, sweep=args.sweep, analyse=lambda t: analysis_for(args, t),
                                        jobs=args.jobs, scheduler=args.scheduler,
                                        on_trial=bar.update if bar is not None else None,
                                        store=not getattr(args, "no_cache", False),
                                        resolution=plan_resolution(task, plan))
    finally:
        if bar is not None:
            bar.close()
    print(comparison_table(doc))
    for miss in doc["no_plan"]:
        print(f"no plan at {miss['sweep']}: {miss['reason']}")
    if args.json:
        atomic_write(args.json, json.dumps(doc, indent=1) + "\n")
        print(f"results written to {args.json}")
    if args.figure:
        from pfplan.figures import draw_comparison

        draw_comparison(doc, args.figure)
        print(f"figure written to {args.figure}")
    return 0


def _interactive() -> bool:
    return sys.stdin is not None and sys.stdin.isatty()


def _wait_for_viewer(meshcat, seconds: float = 30.0) -> None:
    """Give a person time to open the live page: wait (at most ``seconds``) for a browser."""
    if not _interactive():
        return
    print(f"waiting up to {seconds:.0f} s for a browser to connect...", flush=True)
    end = time.monotonic() + seconds
    while meshcat.GetNumActiveConnections() == 0 and time.monotonic() < end:
        time.sleep(0.2)
