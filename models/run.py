"""Plans executed in Drake: Monte Carlo trials, and the ``simulate`` / ``compare`` verbs.

A trial (DESIGN.md §7) draws its errors with :func:`pfplan.trials.draw_trial`, runs the
executor (:class:`pfplan.executor.Executor`) as the policy of a controller on the Drake
scene, and is judged twice: the executor must recognise a goal state from sensing, and
the simulator's true contacts must confirm it (touching every goal part).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from controllers.command import Command
from models.scene import Push
from models.trial import TrialLog, run_trial
from pfplan.errors import PfplanError, PlanFileError
from pfplan.executor import Executor, Operators
from pfplan.outcomes import Outcome
from pfplan.outputs import atomic_write, guard_output
from pfplan.pipeline import Analysis, solve
from pfplan.plan_io import read_plan
from pfplan.plan_model import Plan
from pfplan.spec import Task, load_task
from pfplan.stillness import StillWatch
from pfplan.trials import PUSH_DURATION, TrialDraw, draw_trial, summarise

#: ``format`` of the results documents of ``simulate --json`` and ``compare --json``
RESULTS_FORMAT = "pfplan.results/1"
#: the executor decides every this many controller periods (controllers.base.PERIOD each)
DECISION_EVERY = 5


class ExecutorPolicy:
    """Adapter: the pure executor as a ``policy(t, q, f) -> Command`` for the controllers."""

    def __init__(self, executor: Executor):
        self.ex = executor
        self._cmd = Command.stop()
        self._k = 0
        self.goal_time: float | None = None

    def __call__(self, t: float, q: np.ndarray, f: np.ndarray) -> Command:
        self._k += 1
        if self._k % DECISION_EVERY != 1 and self._cmd.outcome is None:
            return self._cmd
        d = self.ex.decide(t, q, f)
        if d.outcome is not None:
            if d.outcome == Outcome.SUCCESS and self.goal_time is None:
                self.goal_time = t
            self._cmd = Command.stop(state=d.state, outcome=d.outcome)
        elif d.spec is not None:
            self._cmd = Command(self.ex.mode, d.spec, state=d.state)
        elif d.state is None:  # nothing identified yet: stand still
            self._cmd = Command.stop(state=d.state)
        else:  # keep applying the last command (a goal state holding before success)
            self._cmd = Command(self._cmd.mode, self._cmd.spec, state=d.state)
        return self._cmd


def judge(task: Task, log: TrialLog, outcome: Outcome | None) -> tuple[bool, Outcome | None]:
    """Success only when the executor saw a goal state and the true contacts confirm it."""
    goal = set(task.goal.contacts)
    if outcome == Outcome.SUCCESS:
        if goal <= set(log.contacts):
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
            realtime: bool = False) -> tuple[dict, TrialLog]:
    """One trial of the plan under one control mode, with the draw's push if it has one; a
    run that diverges is a failed trial whose reason is the fault."""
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


def plan_resolution(task: Task, plan: Plan | None) -> float | None:
    """The resolution a plan file was made at, when it is not the task's (``plan --resolution``),
    so that it is executed on the partition it was planned on; ``None`` for the task's own."""
    if plan is None or abs(plan.resolution - task.planning.resolution) <= 1e-6 * task.planning.resolution:
        return None
    return float(plan.resolution)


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


def results_table(results: list[dict]) -> str:
    from pfplan.report import table

    rows = []
    for r in results:
        t, f = r["time_to_goal"], r["peak_force"]
        rows.append([r["mode"], f"{r['successes']}/{r['trials']}", f"{100 * r['success_rate']:.0f}%",
                     "-" if t["mean"] is None else f"{t['mean']:.2f} / {t['p95']:.2f}",
                     "-" if f["mean"] is None else f"{f['mean']:.1f} / {f['max']:.1f}", str(r["replans"]),
                     " ".join(f"{k}:{v}" for k, v in r["failures"].items()) or "-",
                     "-" if r["realtime_factor"] is None else f"{r['realtime_factor']:.1f}x"])
    return table(rows, ["mode", "success", "rate", "time to goal mean/p95 (s)", "peak force mean/max (N)",
                        "replans", "failures", "real-time"])


def simulate_cli(args) -> int:
    """``pfplan simulate``: cheap checks first (flags, outputs, task, plan file), then the work."""
    from pfplan.cli import analysis_for, note
    from pfplan.errors import UsageError
    from models.campaign import run_campaign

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
    task = load_task(args.task)
    plan = read_plan(args.plan, task) if args.plan else None
    an = analysis_for(args, task, plan_resolution(task, plan))
    ops = operators_for(an, plan, args.plan)
    meshcat = None
    if args.meshcat:
        from pydrake.geometry import Meshcat, MeshcatParams

        meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
        print(f"Meshcat: {meshcat.web_url()} (running in real time)", flush=True)
        _wait_for_viewer(meshcat)
    res = run_campaign(an, ops, args.mode, args.trials, args.seed, push=args.push, record=args.record,
                       record_trial=args.record_trial, meshcat=meshcat, realtime=args.meshcat, quiet=args.quiet,
                       offset_scale=args.offset_scale)
    print(results_table([res]))
    if args.push > 0:
        print(f"push {args.push:g} N: began before the end in {res['pushed']} of {res['trials']} trials; "
              f"{res['recovered']} of those reached the goal")
    faults = [r for r in res["runs"] if r.get("fault")]
    for r in faults[:5]:
        print(f"trial {r['trial']}: {r['fault']}")
    if args.record:
        print(f"replay of trial {res['recorded_trial']} written to {args.record} (open it in a browser; works offline)")
    if args.json:
        atomic_write(args.json, json.dumps({"format": RESULTS_FORMAT, **res}, indent=1) + "\n")
        print(f"results written to {args.json}")
    if meshcat is not None and _interactive():
        print("the view stays up until Ctrl-C", flush=True)
        try:
            while True:
                import time

                time.sleep(1.0)
        except KeyboardInterrupt:
            note(args, "stopped")
    return 0


def _interactive() -> bool:
    return sys.stdin is not None and sys.stdin.isatty()


def _wait_for_viewer(meshcat, seconds: float = 30.0) -> None:
    """Give a person time to open the live page: wait (at most ``seconds``) for a browser."""
    import time

    if not (sys.stdin is not None and sys.stdin.isatty()):
        return
    print(f"waiting up to {seconds:.0f} s for a browser to connect...", flush=True)
    end = time.monotonic() + seconds
    while meshcat.GetNumActiveConnections() == 0 and time.monotonic() < end:
        time.sleep(0.2)


# ---------------------------------------------------------------------- baseline


def goal_configuration(an: Analysis) -> np.ndarray:
    """A nominal configuration of the goal: the centre of the goal hypotheses' samples."""
    goal = set(an.task.goal.contacts)
    pts = [h.points for h in an.cs.hypotheses if h.surfaces and goal <= h.parts]
    if not pts:
        raise PfplanError("no sampled configuration touches all goal parts")
    best = min(pts, key=len)  # the most specific hypothesis (a formation has few points)
    return best.mean(axis=0)


def run_baseline(an: Analysis, draw: TrialDraw, tol: float = 1e-4) -> dict:
    """Position control alone: move straight to the nominal goal configuration, then stop.

    It stops on arrival (within ``tol``) or when blocked for ``control.jam_time``; it
    succeeds when the true contacts then touch every goal part.
    """
    task = an.task
    target = goal_configuration(an)
    c = task.control
    scales = an.cs.scales

    still = StillWatch(tol=tol, duration=c.jam_time, since=0.0, q=np.asarray(draw.q0, float))

    def policy(t, q, f):
        d = (target - q) * scales
        if np.linalg.norm(d) <= tol:
            return Command.stop(state="position", outcome=Outcome.ARRIVED)
        if still.update(t, q):  # blocked short of the target: position control is done
            return Command.stop(state="position", outcome=Outcome.STALLED)
        return Command.stiffness(d, c.stiffness, min(c.lead, float(np.linalg.norm(d))), state="position")

    log = run_trial(task, policy, "stiffness", draw.q0, offset_W=draw.offset_W, ft_bias=draw.ft_bias,
                    ft_noise_std=draw.ft_noise_std, rng=np.random.default_rng([draw.index, 7]))
    ok = set(task.goal.contacts) <= set(log.contacts)
    return {"trial": draw.index, "success": ok, "reason": None if ok else Outcome.GOAL_NOT_TOUCHED,
            "time": log.sim_time, "peak_force": log.peak_force, "replans": 0, "sim_time": log.sim_time,
            "wall_time": log.wall_time, "contacts": log.contacts, "offset": draw.offset.tolist()}


def compare_cli(args) -> int:
    """``pfplan compare``: every mode and the position-only baseline on the same draws."""
    from pfplan.cli import analysis_for
    from pfplan.progress import trial_bar
    from models.campaign import run_campaign

    inputs = (args.task, args.plan)
    if args.json:
        guard_output(args.json, "results", "--json", inputs, args.force)
    if args.figure:
        guard_output(args.figure, "png", "--figure", inputs, args.force)
    task = load_task(args.task)
    plan = read_plan(args.plan, task) if args.plan else None
    an = analysis_for(args, task, plan_resolution(task, plan))
    ops = operators_for(an, plan, args.plan)
    results = [run_campaign(an, ops, m, args.trials, args.seed, push=args.push, quiet=args.quiet)
               for m in args.modes]
    base = [run_baseline(an, draw_trial(task, args.seed, i))
            for i in trial_bar(range(args.trials), "position only", args.quiet)]
    results.append(summarise(task, "position only", args.seed, base))
    print(results_table(results))
    if args.json:
        atomic_write(args.json, json.dumps([{"format": RESULTS_FORMAT, **r} for r in results], indent=1) + "\n")
        print(f"results written to {args.json}")
    if args.figure:
        _compare_figure(results, args.figure)
        print(f"figure written to {args.figure}")
    return 0


def _compare_figure(results: list[dict], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [r["mode"] for r in results]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    axes[0].bar(names, [100 * r["success_rate"] for r in results], color="tab:green")
    axes[0].set_ylabel("success (%)")
    axes[0].set_ylim(0, 105)
    axes[1].bar(names, [r["time_to_goal"]["mean"] or 0 for r in results], color="tab:blue")
    axes[1].set_ylabel("mean time to goal (s)")
    for i, r in enumerate(results):
        if r["time_to_goal"]["mean"] is None:  # no trial reached the goal: no time to show
            axes[1].text(i, 0, "none\nreached", ha="center", va="bottom", fontsize=8)
    axes[2].bar(names, [r["peak_force"]["max"] or 0 for r in results], color="tab:red")
    axes[2].set_ylabel("max peak force (N)")
    for ax in axes:
        ax.tick_params(axis="x", rotation=20)
    fig.suptitle(f"{results[0]['task']}: {results[0]['trials']} trials per mode, seed {results[0]['seed']}")
    fig.tight_layout()
    from pfplan.figures import save_figure

    save_figure(fig, path)
    plt.close(fig)
