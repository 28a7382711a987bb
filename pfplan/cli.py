"""The command line (DESIGN.md §10): one library call per verb.

Errors are one line on stderr and a non-zero exit code (2 bad input, 3 no plan); set
``PFPLAN_DEBUG=1`` to see the traceback of an unexpected failure. The Drake side is
imported lazily, inside ``simulate``, ``compare`` and ``view``.
"""

from __future__ import annotations

import argparse
import os
import sys
from pfplan.errors import PfplanError, PlanFileError
from pfplan.outputs import guard_output


class _Parser(argparse.ArgumentParser):
    """argparse, with bad arguments reported on one line (and ``--help`` for the usage)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="pfplan", description="Fine-motion planning with position/force states")
    sub = p.add_subparsers(dest="verb", required=True, parser_class=_Parser)

    c = sub.add_parser("check", help="validate a task file and print what it describes")
    c.add_argument("task")

    pl = sub.add_parser("plan", help="PF-states, CGraph and SOLGraph of a task")
    pl.add_argument("task")
    pl.add_argument("-o", "--output", help="write the plan file (JSON) here")
    pl.add_argument("--from", dest="from_state", metavar="STATE", help="plan from this PF-state only")
    pl.add_argument("--figure", help="write a PNG of the SP map, CGraph and SOLGraph")
    pl.add_argument("--resolution", type=float, help="grid cell as a fraction of U (default: the task's)")
    pl.add_argument("--seed", type=int, default=0, help="seed of any random draw (recorded in the plan)")

    s = sub.add_parser("simulate", help="execute a plan in Drake")
    s.add_argument("task")
    s.add_argument("--plan", help="plan file (default: plan the task now)")
    s.add_argument("--mode", choices=("damping", "stiffness", "hybrid"), default="damping")
    s.add_argument("--trials", type=int, default=1)
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--json", help="write results here")
    s.add_argument("--meshcat", action="store_true", help="serve a live view on localhost, in real time")
    s.add_argument("--record", help="write a self-contained HTML replay of the first trial")

    cm = sub.add_parser("compare", help="success, time and force per control mode and a position-only baseline")
    cm.add_argument("task")
    cm.add_argument("--modes", default="damping,stiffness,hybrid")
    cm.add_argument("--trials", type=int, default=10)
    cm.add_argument("--seed", type=int, default=0)
    cm.add_argument("--json")
    cm.add_argument("--figure", help="write a PNG bar chart")

    v = sub.add_parser("view", help="the sampled C-space coloured by SP, in Meshcat")
    v.add_argument("task")
    v.add_argument("--html", help="save the page here")
    return p


def cmd_check(args) -> int:
    from pfplan.geometry import check_start
    from pfplan.report import describe_task
    from pfplan.spec import load_task

    from pfplan.errors import UnsupportedTaskError
    from pfplan.pipeline import check_supported

    task = load_task(args.task)
    check_start(task)
    print(describe_task(task))
    print("ok: the task file is valid and the start is collision-free")
    try:
        check_supported(task)
    except UnsupportedTaskError as exc:
        print(f"note: `pfplan plan` cannot plan it yet: {exc}")
    return 0


def cmd_plan(args) -> int:
    from pfplan.pipeline import analyse, solve
    from pfplan.plan_io import plan_document, write_plan
    from pfplan.report import describe_partition, describe_solution
    from pfplan.spec import load_task

    task = load_task(args.task)
    if args.resolution is not None and not 0 < args.resolution <= 1:
        raise PlanFileError(f"--resolution: expected a fraction of U in (0, 1], got {args.resolution}")
    if args.output:
        guard_output(args.output, (".json",), "-o")
    if args.figure:
        guard_output(args.figure, (".png",), "--figure")
    an = analyse(task, args.resolution)
    print(describe_partition(an))
    sol = solve(an, args.from_state)
    print(describe_solution(an, sol))
    t = an.timings
    print("time: " + ", ".join(f"{k} {v:.2f} s" for k, v in t.items()) + f" ({an.cs.fcl_queries} FCL queries)")
    if args.output:
        write_plan(plan_document(an, sol, seed=args.seed), args.output)
        print(f"plan written to {args.output}")
    if args.figure:
        from pfplan.figures import draw_graphs

        draw_graphs(an, sol, args.figure)
        print(f"figure written to {args.figure}")
    return 0


def cmd_simulate(args) -> int:
    try:
        from models.run import simulate_cli
    except ImportError as exc:
        raise PfplanError(f"simulate needs the Drake side (models/): {exc}") from None
    return simulate_cli(args)


def cmd_compare(args) -> int:
    try:
        from models.run import compare_cli
    except ImportError as exc:
        raise PfplanError(f"compare needs the Drake side (models/): {exc}") from None
    return compare_cli(args)


def cmd_view(args) -> int:
    try:
        from models.view import view_cli
    except ImportError as exc:
        raise PfplanError(f"view needs the Drake side (models/): {exc}") from None
    return view_cli(args)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit code."""
    args = _parser().parse_args(argv)
    verbs = {"check": cmd_check, "plan": cmd_plan, "simulate": cmd_simulate, "compare": cmd_compare,
             "view": cmd_view}
    try:
        return verbs[args.verb](args)
    except PfplanError as exc:
        print(f"pfplan {args.verb}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"pfplan {args.verb}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug: one line, the traceback on request
        if os.environ.get("PFPLAN_DEBUG"):
            raise
        print(f"pfplan {args.verb}: internal error: {type(exc).__name__}: {exc} (PFPLAN_DEBUG=1 shows the traceback)",
              file=sys.stderr)
        return 70


if __name__ == "__main__":
    sys.exit(main())
