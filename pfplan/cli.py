"""The command line (DESIGN.md §10): one library call per verb.

Exit codes: 0 ok, 2 bad input (a flag, a task or plan file, an output that may not be
written), 3 no plan, 4 a valid task the planner cannot handle yet, 130 interrupted, 141
stdout closed by its reader (``| head``), 70 an internal error (a bug: the message and a
request to report it; ``PFPLAN_DEBUG=1`` shows the traceback). Errors are one line on
stderr. The verbs ``simulate`` and ``compare`` are in :mod:`pfplan.cli_simulate`, ``view``
in :mod:`pfplan.cli_view`; they import the Drake side lazily.
"""

from __future__ import annotations

import argparse
import os
import sys

# one BLAS thread unless the user asks for more: set before numpy is first imported (the imports
# below). The planner's products are small; OpenBLAS's extra threads only spin, which costs CPU
# time (and wall time on a shared machine) and changes no result (BENCHMARKS.md, "Plan time after
# the frontier, normals and planner-pass speed-up").
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from pfplan.errors import PfplanError, PlanFileError  # noqa: E402
from pfplan.outputs import atomic_write, guard_output  # noqa: E402
from pfplan.spec import MODES  # noqa: E402
from pfplan.trials import BASELINES  # noqa: E402

#: where to report internal errors
ISSUES = "the pfplan issue tracker"


class _Parser(argparse.ArgumentParser):
    """argparse, with bad arguments reported on one line (and ``--help`` for the usage)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class _Help(argparse.ArgumentDefaultsHelpFormatter):
    """Help that shows each flag's default (only where there is one to show)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if action.default is None or action.default is False or action.default == argparse.SUPPRESS \
                or "%(default)" in text or "default:" in text:
            return text
        return text + " (default: %(default)s)"


def _int_at_least(low: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {value}")
        return value

    parse.__name__ = f"integer >= {low}"
    return parse


def _number(low: float, high: float | None = None, low_open: bool = False):
    def parse(text: str) -> float:
        import math

        try:
            value = float(text)
        except ValueError:
            value = math.nan
        ok = math.isfinite(value) and (value > low if low_open else value >= low) and (high is None or value <= high)
        if not ok:
            span = f"{'(' if low_open else '['}{low:g}, {high:g}]" if high is not None else f">= {low:g}"
            raise argparse.ArgumentTypeError(f"expected a number {'in ' if high is not None else ''}{span}, "
                                             f"got {text!r}")
        return value

    parse.__name__ = "number"
    return parse


def _compare_modes(text: str) -> list[str]:
    """``compare --modes``: a comma-separated list of control modes and baselines, each once."""
    allowed = (*MODES, *BASELINES)
    modes = [m.strip() for m in text.split(",") if m.strip()]
    bad = [m for m in modes if m not in allowed]
    if bad or not modes or len(set(modes)) != len(modes):
        raise argparse.ArgumentTypeError(f"expected a comma-separated list of {', '.join(allowed)} (each once), "
                                         f"got {text!r}")
    return modes


#: what ``compare --sweep`` varies, and the values each takes
SWEEPS = {"position": "factors > 0 of the position uncertainty", "friction": "friction coefficients >= 0"}


def _sweep(text: str) -> tuple[str, list[float]]:
    import math

    variable, sep, values = text.partition("=")
    variable = variable.strip()
    want = "; ".join(f"{k}=V1,V2,... ({v})" for k, v in SWEEPS.items())
    if not sep or variable not in SWEEPS:
        raise argparse.ArgumentTypeError(f"expected {want}, got {text!r}")
    out = []
    for v in values.split(","):
        try:
            x = float(v)
        except ValueError:
            x = math.nan
        if not math.isfinite(x) or (x <= 0 if variable == "position" else x < 0) or x in out:
            raise argparse.ArgumentTypeError(f"expected {variable}=V1,V2,... with distinct {SWEEPS[variable]}, "
                                             f"got {text!r}")
        out.append(x)
    return variable, out


def _all_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _record_trial(text: str):
    if text == "first-failure":
        return text
    try:
        return _int_at_least(0)(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"expected a trial number >= 0 or 'first-failure', got {text!r}") from None


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="pfplan", description="Fine-motion planning with position/force states (Suarez & Basanez "
                "1989), executed in Drake. Exit codes: 0 ok, 2 bad input, 3 no plan, 4 unsupported task, 70 bug.")
    sub = p.add_subparsers(dest="verb", required=True, parser_class=_Parser, metavar="VERB")

    def verb(name, helptext):
        return sub.add_parser(name, help=helptext, description=helptext, formatter_class=_Help)

    def task_arg(v):
        v.add_argument("task", metavar="TASK.yaml", help="the task file (YAML, schema in DESIGN.md section 8)")

    def common(v, writes=True, analyses=True):
        v.add_argument("--quiet", "-q", action="store_true", help="no progress bars or notes on stderr")
        if analyses:
            v.add_argument("--no-cache", action="store_true",
                           help="analyse the task afresh, neither reading nor writing the analysis cache "
                                "($PFPLAN_CACHE, default ~/.cache/pfplan) nor the run-time store beside it")
        if writes:
            v.add_argument("--force", action="store_true",
                           help="replace existing output files even when they are not of the kind written "
                                "(inputs are never replaced)")

    c = verb("check", "validate a task file and print what it describes")
    task_arg(c)

    pl = verb("plan", "PF-states, CGraph and SOLGraph of a task")
    task_arg(pl)
    pl.add_argument("-o", "--output", metavar="PLAN.json", help="write the plan file (JSON) here")
    pl.add_argument("--from", dest="from_state", metavar="STATE",
                    help="plan from this PF-state only (default: from the states of the task's start region)")
    pl.add_argument("--figure", metavar="FIG.png", help="write a PNG of the SP map, CGraph and SOLGraph")
    pl.add_argument("--resolution", type=_number(0.0, 1.0, low_open=True), metavar="R",
                    help="grid cell as a fraction of U, in (0, 1] (default: the task's planning.resolution)")
    pl.add_argument("--seed", type=_int_at_least(0), default=0, metavar="S",
                    help="seed of any random draw (recorded in the plan)")
    common(pl)

    s = verb("simulate", "execute a plan in Drake: Monte Carlo trials under one control mode")
    task_arg(s)
    s.add_argument("--plan", metavar="PLAN.json", help="plan file from `pfplan plan -o` (default: plan the task now)")
    s.add_argument("--mode", choices=MODES, default="damping", help="control mode that executes the operators")
    s.add_argument("--trials", type=_int_at_least(1), default=1, metavar="N", help="number of trials (>= 1)")
    s.add_argument("--seed", type=_int_at_least(0), default=0, metavar="S",
                   help="seed of the trials' draws (offset, F/T bias and noise, start, push); trial i uses "
                        "numpy default_rng([S, i])")
    s.add_argument("--push", type=_number(0.0), default=0.0, metavar="NEWTONS",
                   help="a force pulse of this many newtons on the part, once per trial, at a random time and "
                        "direction drawn from the trial's seed (0: none)")
    s.add_argument("--offset-scale", type=_number(0.0), default=1.0, metavar="K",
                   help="draw the true environment offset in +-K*U instead of +-U; K > 1 puts the true pose "
                        "beyond the task's declared position uncertainty")
    s.add_argument("--json", metavar="RESULTS.json", help="write the results document here")
    s.add_argument("--meshcat", action="store_true",
                   help="serve a live view on localhost and run in real time; on a terminal it keeps serving "
                        "after the trials until Ctrl-C")
    s.add_argument("--record", metavar="REPLAY.html", help="write a self-contained HTML replay of one trial")
    s.add_argument("--record-trial", type=_record_trial, default=0, metavar="K",
                   help="the trial --record replays: a trial number, or 'first-failure' (trial 0 when none fails)")
    common(s)

    cm = verb("compare", "success with Wilson intervals, paired tests, time and force per control mode and baseline, "
                         "on the same draws")
    task_arg(cm)
    cm.add_argument("--plan", metavar="PLAN.json", help="plan file from `pfplan plan -o` (default: plan the task now)")
    allowed = ", ".join((*MODES, *BASELINES))
    cm.add_argument("--modes", type=_compare_modes, default=[*MODES, *BASELINES], metavar="M1,M2",
                    help=f"comma-separated control modes and baselines, from {allowed} (default: all five)")
    cm.add_argument("--trials", type=_int_at_least(1), default=10, metavar="N", help="trials per mode (>= 1)")
    cm.add_argument("--seed", type=_int_at_least(0), default=0, metavar="S",
                    help="seed of the draws; trial k of every mode and baseline sees the same draw "
                         "(numpy default_rng([S, k]))")
    cm.add_argument("--push", type=_number(0.0), default=0.0, metavar="NEWTONS",
                    help="a force pulse per trial of every mode and baseline, as for simulate (0: none)")
    cm.add_argument("--sweep", type=_sweep, metavar="VAR=V1,V2",
                    help="plan and run afresh at each value: position=0.5,1,2 multiplies the position uncertainty "
                         "(and the drawn offsets); friction=0,0.2 sets the friction coefficient")
    cm.add_argument("--jobs", type=_int_at_least(1), default=_all_cores(), metavar="N",
                    help="worker processes for the trials (results do not depend on it)")
    cm.add_argument("--scheduler", metavar="ADDRESS",
                    help="run the trials on the Dask distributed cluster at ADDRESS (tcp://host:8786; "
                         "pip install 'pfplan[dask]'); --jobs is then ignored")
    cm.add_argument("--json", metavar="RESULTS.json",
                    help="write {task, seed, trials, rows, pairs} here (a row per mode and sweep point)")
    cm.add_argument("--figure", metavar="FIG.png",
                    help="write a PNG of the success rates with 95%% intervals (against the sweep variable)")
    common(cm)

    v = verb("view", "the sampled C-space coloured by SP, in Meshcat (served live until Ctrl-C, or saved)")
    task_arg(v)
    v.add_argument("--html", metavar="PAGE.html", help="save a self-contained page here instead of serving it")
    common(v)
    return p


def note(args, text: str) -> None:
    """A line on stderr, unless ``--quiet``."""
    if not getattr(args, "quiet", False):
        print(text, file=sys.stderr, flush=True)


def analysis_for(args, task, resolution: float | None = None):
    """The analysis of ``task`` for a verb: through the cache unless ``--no-cache``, with a
    progress bar, and with the warnings of :func:`pfplan.diagnostics.warnings_for` on stderr."""
    from pfplan.cache import analyse_cached
    from pfplan.diagnostics import warnings_for
    from pfplan.progress import StageBar

    bar = StageBar(f"analysing {task.name}", ("contact space", "partition", "cgraph", "operators"),
                   quiet=getattr(args, "quiet", False))
    try:
        an, cache = analyse_cached(task, resolution, use_cache=not getattr(args, "no_cache", False), on_stage=bar)
    finally:
        bar.close()
    if cache.status == "rebuilt":
        note(args, f"note: analysis cache entry {cache.path} was rebuilt ({cache.reason})")
    elif cache.reason:
        note(args, f"note: {cache.reason}")
    for w in warnings_for(an):
        note(args, f"warning: {w}")
    return an


def cmd_check(args) -> int:
    from pfplan.errors import UnsupportedTaskError
    from pfplan.fcl_scene import check_start
    from pfplan.pipeline import check_supported
    from pfplan.report import describe_meshes, describe_task
    from pfplan.spec import load_task

    task = load_task(args.task)
    check_start(task)
    print(describe_task(task))
    meshes = describe_meshes(task)
    if meshes:
        print(meshes)
    print("ok: the task file is valid and the start is collision-free")
    try:
        check_supported(task)
    except UnsupportedTaskError as exc:
        print(f"note: `pfplan plan` cannot plan it yet: {exc}")
    return 0


def cmd_plan(args) -> int:
    from pfplan.pipeline import check_supported, solve
    from pfplan.plan_io import dumps, plan_document
    from pfplan.report import describe_partition, describe_solution
    from pfplan.spec import load_task

    inputs = (args.task,)
    if args.output:
        guard_output(args.output, "plan", "-o", inputs, args.force)
    if args.figure:
        guard_output(args.figure, "png", "--figure", inputs, args.force)
        if args.output and os.path.abspath(args.output) == os.path.abspath(args.figure):
            raise PlanFileError(f"--figure: {args.figure} is also the -o file; give two names")
    task = load_task(args.task)
    if task.n == 6 and args.resolution is not None:
        from pfplan.errors import UsageError
        from pfplan.on_demand.six_dof import CELL_IN_U

        raise UsageError(f"--resolution: got {args.resolution:g}; six-dof tasks are planned on a fixed grid of "
                         f"{CELL_IN_U:g} U cells (pfplan/on_demand/six_dof.py), so leave it out")
    check_supported(task, args.resolution)
    an = analysis_for(args, task, args.resolution)
    print(f"method: {an.method}" + (f" (planning.method: {task.planning.method})" if task.planning.method == "auto"
                                    else "") + _explored(an))
    print(describe_partition(an))
    try:
        sol = solve(an, args.from_state)
    except PfplanError as exc:
        from pfplan.diagnostics import no_plan_message

        text = no_plan_message(an, exc)
        if text != str(exc):
            raise type(exc)(text) from None
        raise
    print(describe_solution(an, sol))
    t = an.timings
    decided = getattr(an.cs.oracle, "decided", 0)  # box pairs settled without FCL (pfplan/box_overlap.py)
    print("time: " + ", ".join(f"{k} {v:.2f} s" for k, v in t.items()) + f" ({an.cs.fcl_queries:,} FCL queries"
          + (f", {decided:,} box pairs decided by their separating axes" if decided else "")
          + (", analysis read from the cache)" if "cache_load" in t else ")"))
    if args.output:
        atomic_write(args.output, dumps(plan_document(an, sol, seed=args.seed)))
        print(f"plan written to {args.output}")
    if args.figure:
        from pfplan.figures import draw_graphs

        draw_graphs(an, sol, args.figure)
        print(f"figure written to {args.figure}")
    return 0


def _explored(an) -> str:
    """What an on-demand analysis explored, for the method line (empty for dense)."""
    e = an.explored
    if not e:
        return ""
    cell = ""
    if an.task.n == 6:
        from pfplan.on_demand.six_dof import CELL_IN_U

        cell = f" (cell {CELL_IN_U:g} U in six dofs; planning.resolution is not used)"
    return (f"; explored {e['cells']:,} of {e['grid_cells']:,} grid cells{cell}, {e['blocks']} discovery blocks, "
            f"{e['lp_solves']} LP solves")


def cmd_simulate(args) -> int:
    from pfplan.cli_simulate import simulate

    return simulate(args)


def cmd_compare(args) -> int:
    from pfplan.cli_simulate import compare

    return compare(args)


def cmd_view(args) -> int:
    from pfplan.cli_view import view

    return view(args)


def _quiet_stdout() -> None:
    """After a broken pipe: send what is left of stdout to /dev/null, so exit does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, AttributeError, ValueError):
        pass


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit code."""
    args = _parser().parse_args(argv)
    verbs = {"check": cmd_check, "plan": cmd_plan, "simulate": cmd_simulate, "compare": cmd_compare,
             "view": cmd_view}
    try:
        code = verbs[args.verb](args)
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        _quiet_stdout()
        return 141
    except PfplanError as exc:
        text = str(exc).replace("\r", "\\r").replace("\n", "\\n")  # one line, whatever a value held
        print(f"pfplan {args.verb}: error: {text}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"pfplan {args.verb}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug: one line, the traceback on request
        if os.environ.get("PFPLAN_DEBUG"):
            raise
        text = str(exc).strip().splitlines()
        print(f"pfplan {args.verb}: internal error (a bug in pfplan): {type(exc).__name__}: "
              f"{text[0] if text else ''}; please report it to {ISSUES} with the command and the task file "
              "(PFPLAN_DEBUG=1 shows the traceback)", file=sys.stderr)
        return 70


if __name__ == "__main__":
    sys.exit(main())
