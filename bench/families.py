"""Generated task families: plan each task, run trials per mode, report success overall and worst.

    .venv/bin/python bench/families.py --slots 26 --corners 6 --trials 20 --seed 1 --json out/families.json

Every task of ``pfplan.families.family(seed, slots, corners)`` must plan soundly or be
refused with the reason; each planned task runs ``--trials`` trials in each mode (paired
draws: trial k of every mode has the same offsets and start). The table lists, per mode,
successes over all trials, the worst task, and the runs that ended in ``loop limit`` on a
task whose plan reported no unavoidable loop. ``--jobs 2`` runs tasks in two processes.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pfplan.spec import MODES  # noqa: E402


def run_task(doc: dict, trials: int, seed: int, modes: tuple = MODES) -> dict:
    from pfplan.errors import PfplanError
    from pfplan.run_operators import Operators
    from pfplan.pipeline import analyse, solve
    from pfplan.solution import soundness
    from pfplan.spec import task_from_dict
    from models.runner import run_trials

    out = {"name": doc["name"], "summary": doc["summary"]}
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        an = analyse(task_from_dict(doc))
        sol = solve(an)
    except PfplanError as exc:
        out.update(refused=str(exc), plan_time=time.perf_counter() - t0, plan_cpu=time.process_time() - c0)
        return out
    out["plan_time"] = time.perf_counter() - t0
    out["plan_cpu"] = time.process_time() - c0
    out["states"] = len(an.partition.states)
    out["solgraph"] = len(sol.states)
    out["problems"] = soundness(an.space, sol)
    out["unavoidable_loops"] = sum(lp.kind == "repetitive" for lp in sol.loops)
    ops = Operators.from_solution(an, sol)
    out["modes"] = {}
    for mode in modes:
        res = run_trials(an, ops, mode, trials, seed, progress=False)
        out["modes"][mode] = {"successes": res["successes"], "trials": res["trials"], "failures": res["failures"],
                              "replans": res["replans"],
                              "loop_escapes": sum(r.get("loop_escapes", 0) for r in res["runs"]),
                              "failed_trials": [[r["trial"], r["reason"], list(r["states"][-6:])] for r in res["runs"]
                                                if not r["success"]],
                              "realtime_factor": res["realtime_factor"]}
    return out


def report(results: list[dict], seed: int, trials: int, wall: float) -> None:
    """Print the family's table per mode (successes over all, the worst task, loop counts), the
    refusals with their reasons, the unsound plans and each task's failure reasons."""
    from pfplan.report import table

    planned = [r for r in results if "modes" in r]
    refused = [r for r in results if "refused" in r]
    rows = []
    run = [m for m in MODES if planned and m in planned[0]["modes"]]  # the modes this run ran
    for mode in run:
        ok = sum(r["modes"][mode]["successes"] for r in planned)
        n = sum(r["modes"][mode]["trials"] for r in planned)
        worst = min(planned, key=lambda r: r["modes"][mode]["successes"] / r["modes"][mode]["trials"])
        wm = worst["modes"][mode]
        bad_loops = sum(r["modes"][mode]["failures"].get("loop limit", 0) for r in planned
                        if r["unavoidable_loops"] == 0)
        esc = sum(r["modes"][mode]["loop_escapes"] for r in planned)
        rows.append([mode, f"{ok}/{n}", f"{100 * ok / n:.1f}%", f"{worst['name']} {wm['successes']}/{wm['trials']}",
                     str(bad_loops), str(esc)])
    print(f"{len(results)} generated tasks (seed {seed}): {len(planned)} planned, {len(refused)} refused; "
          f"{sum(not r['problems'] for r in planned)} sound of {len(planned)}; "
          f"{sum(r['unavoidable_loops'] > 0 for r in planned)} with a repetitive loop the planner could not avoid; "
          f"{trials} trials per task and mode; {wall:.0f} s")
    print(table(rows, ["mode", "success", "rate", "worst task", "loop limit w/o reported loop", "loop escapes"]))
    for r in refused:
        print(f"refused: {r['name']}: {r['refused']}")
    unsound = [r for r in planned if r["problems"]]
    for r in unsound:
        print(f"UNSOUND: {r['name']}: {r['problems']}")
    lines = []
    for r in planned:
        fails = {m: r["modes"][m]["failures"] for m in run if r["modes"][m]["failures"]}
        if fails:
            lines.append([r["name"], r["summary"], json.dumps(fails)])
    if lines:
        print(table(lines, ["task", "summary", "failures"]))


def run_family(docs: list[dict], trials: int, seed: int, jobs: int, desc: str = "tasks",
               modes: tuple = MODES) -> tuple[list[dict], float]:
    """:func:`run_task` on every document in ``jobs`` worker processes, with a progress bar: the results in
    the documents' order and the wall seconds; ``modes`` the control modes run (default all)."""
    from tqdm import tqdm

    t0 = time.perf_counter()
    with ProcessPoolExecutor(jobs) as pool:
        futs = [pool.submit(run_task, d, trials, seed, tuple(modes)) for d in docs]
        results = [f.result() for f in tqdm(futs, desc=desc, file=sys.stderr)]
    return results, time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--slots", type=int, default=26, help="generated slot tasks (default 26)")
    ap.add_argument("--corners", type=int, default=6, help="generated slanted-corner tasks (default 6)")
    ap.add_argument("--trials", type=int, default=20, help="trials per task and mode (default 20)")
    ap.add_argument("--seed", type=int, default=1, help="family and trial seed (default 1)")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    ap.add_argument("--json", help="write every task's results here")
    args = ap.parse_args(argv)

    from pfplan.families import family

    results, wall = run_family(family(args.seed, args.slots, args.corners), args.trials, args.seed, args.jobs)
    report(results, args.seed, args.trials, wall)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps({"seed": args.seed, "trials": args.trials, "tasks": results},
                                              indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
