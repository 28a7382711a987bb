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
from pfplan.errors import DependencyError, UsageError
from pfplan.outputs import atomic_write, guard_output
from pfplan.plan_io import plan_resolution, read_plan
from pfplan.report import results_table
from pfplan.spec import load_task
from pfplan.trials import RESULTS_FORMAT, draw_trial, summarise


def _drake(verb: str):
    """The trial runner and campaign modules, or a :class:`DependencyError` without Drake."""
    try:
        import models.campaign
        import models.runner
    except ImportError as exc:
        raise DependencyError(f"{verb} needs the Drake side (models/): {exc}") from None
    return models.runner, models.campaign


def _task_and_operators(args, runner):
    """The task, its analysis (at the plan's resolution) and the operators to execute."""
    task = load_task(args.task)
    plan = read_plan(args.plan, task) if args.plan else None
    an = analysis_for(args, task, plan_resolution(task, plan))
    return task, an, runner.operators_for(an, plan, args.plan)


def _write_results(path: str, results: dict | list[dict]) -> None:
    if isinstance(results, dict):
        doc: dict | list = {"format": RESULTS_FORMAT, **results}
    else:
        doc = [{"format": RESULTS_FORMAT, **r} for r in results]
    atomic_write(path, json.dumps(doc, indent=1) + "\n")
    print(f"results written to {path}")


def simulate(args) -> int:
    """``pfplan simulate``: cheap checks first (flags, outputs, task, plan file), then the work."""
    runner, campaign = _drake("simulate")
    inputs = (args.task, args.plan)
    if args.json:
        guard_output(args.json, "results", "--json", inputs, args.force)
    if args.record:
        guard_output(args.record, "html", "--record", inputs, args.force)
        if args.json and Path(args.json).resolve() == Path(args.record).resolve():
            raise UsageError(f"--record: {args.record} is also the --json file; give two names")
    if isinstance(args.record_trial, int) and args.record_trial >= args.trials:
        raise UsageError(f"--record-trial: expected a trial number below --trials {args.trials}, got "
                         f"{args.record_trial}")
    _, an, ops = _task_and_operators(args, runner)
    meshcat = None
    if args.meshcat:
        from pydrake.geometry import Meshcat, MeshcatParams

        meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
        print(f"Meshcat: {meshcat.web_url()} (running in real time)", flush=True)
        _wait_for_viewer(meshcat)
    res = campaign.run_campaign(an, ops, args.mode, args.trials, args.seed, push=args.push, record=args.record,
                                record_trial=args.record_trial, meshcat=meshcat, realtime=args.meshcat,
                                quiet=args.quiet, offset_scale=args.offset_scale)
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
    """``pfplan compare``: every mode and the position-only baseline on the same draws."""
    from pfplan.progress import trial_bar

    runner, campaign = _drake("compare")
    inputs = (args.task, args.plan)
    if args.json:
        guard_output(args.json, "results", "--json", inputs, args.force)
    if args.figure:
        guard_output(args.figure, "png", "--figure", inputs, args.force)
    task, an, ops = _task_and_operators(args, runner)
    results = [campaign.run_campaign(an, ops, m, args.trials, args.seed, push=args.push, quiet=args.quiet)
               for m in args.modes]
    base = [runner.run_baseline(an, draw_trial(task, args.seed, i))
            for i in trial_bar(range(args.trials), "position only", args.quiet)]
    results.append(summarise(task, "position only", args.seed, base))
    print(results_table(results))
    if args.json:
        _write_results(args.json, results)
    if args.figure:
        from pfplan.figures import draw_comparison

        draw_comparison(results, args.figure)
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
