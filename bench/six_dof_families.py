"""The six-dof square-peg family (pfplan/six_dof_families.py): plan each member, run paired trials per mode.

    PYTHONPATH=. PFPLAN_CACHE=/tmp/pfcache-fam9 nice .venv/bin/python bench/six_dof_families.py \\
        --members 5 --trials 10 --seed 1 --dir /tmp/fam9 [--json out.json] [--jobs 1]
    .venv/bin/python bench/six_dof_families.py --members 5 --seed 1 --write square-peg-003 -o /tmp/p3.yaml

Members ``0 .. --members-1`` of ``family(seed, members)`` (``--only NAME`` for some of them) are written to
``--dir/NAME.yaml`` and planned there (``NAME.plan.json``), each in a fresh process as ``pfplan plan`` plans
it (:func:`pfplan.cache.analyse_cached`, so the trials read the analysis back from ``$PFPLAN_CACHE``): the
refusal and its reason, or the plan's soundness (:func:`pfplan.solution.soundness`), CPU seconds and peak
RSS of the planning process, PF-states explored, SOLGraph states. A plan file already there for the same
task is kept (``--replan`` plans again): planning is the expensive part. Then each planned member runs
trials ``0 .. --trials-1`` of ``--seed`` in every mode (:func:`pfplan.trials.draw_trial`: trial k of
every mode has the same offsets, start and sensor errors), in one fresh process per member and in order,
as ``bench/executor_6dof.py`` runs them (:func:`models.runner.run_one`). The table lists per mode the
successes over all trials and the worst member; then each failure's member, mode, trial, reason and last
PF-state (each member's results also go to ``--dir/NAME.trials-SEED-TRIALS.json`` as it ends). ``--write NAME -o FILE`` writes one member's task file for ``pfplan plan`` / ``pfplan simulate``.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import resource
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from family_task import document_yaml  # noqa: E402  (bench/family_task.py)
from pfplan.spec import MODES  # noqa: E402


def write_member(doc: dict, path: Path) -> None:
    """Write ``doc`` as a task file (:func:`family_task.document_yaml`), leaving an identical file untouched."""
    try:
        text = document_yaml(doc)
    except ValueError as exc:
        raise SystemExit(str(exc)) from None
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


def plan_member(task_path: str, plan_path: str) -> dict:
    """Plan one member (in its own process): what ``pfplan plan TASK -o PLAN`` does, with the figures."""
    from pfplan.cache import analyse_cached
    from pfplan.errors import PfplanError
    from pfplan.pipeline import check_supported, solve
    from pfplan.outputs import atomic_write
    from pfplan.plan_io import dumps, plan_document
    from pfplan.solution import soundness
    from pfplan.spec import load_task

    task = load_task(task_path)
    w0, c0 = time.perf_counter(), time.process_time()
    out = {}
    try:
        check_supported(task)
        an, _ = analyse_cached(task)
        sol = solve(an)
    except PfplanError as exc:
        out["refused"] = f"{type(exc).__name__}: {exc}"
    else:
        out["problems"] = [str(p) for p in soundness(an.space, sol)]
        out["states"] = len(an.partition.states)
        out["solgraph"] = len(sol.states)
        out["explored"] = an.explored
        out["repetitive_loops"] = sum(lp.kind == "repetitive" for lp in sol.loops)
        atomic_write(plan_path, dumps(plan_document(an, sol, seed=0)))
    out["plan_wall"] = time.perf_counter() - w0
    out["plan_cpu"] = time.process_time() - c0
    out["peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return out


def trials_member(task_path: str, plan_path: str, trials: int, seed: int, modes: list[str]) -> dict:
    """Paired trials ``0 .. trials-1`` of ``seed`` of one planned member in each mode (in its own process)."""
    from models.runner import operators_for, run_trials
    from pfplan.cache import analyse_cached
    from pfplan.plan_io import plan_resolution, read_plan
    from pfplan.spec import load_task

    task = load_task(task_path)
    plan = read_plan(plan_path, task)
    an, _ = analyse_cached(task, plan_resolution(task, plan))
    ops = operators_for(an, plan, plan_path)
    out = {}
    for mode in modes:
        w0 = time.perf_counter()
        doc = run_trials(an, ops, mode, trials, seed, progress=False)
        records = doc["runs"]
        out[mode] = {"successes": doc["successes"], "trials": doc["trials"], "failures": doc["failures"],
                     "time_to_goal": doc["time_to_goal"], "peak_force": doc["peak_force"], "replans": doc["replans"],
                     "wall": time.perf_counter() - w0,
                     "failed": [{"trial": i, "reason": r["reason"], "last_state": r["states"][-1] if r["states"] else None,
                                 "states": r["states"][-8:]}
                                for i, r in enumerate(records) if not r["success"]]}
    return out


def _fresh(fn, *args):
    """``fn(*args)`` in a fresh process (its peak RSS its own)."""
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(1, mp_context=ctx, max_tasks_per_child=1) as pool:
        return pool.submit(fn, *args).result()


def run_member(doc: dict, folder: Path, trials: int, seed: int, replan: bool, modes: list[str]) -> dict:
    name = doc["name"]
    task_path, plan_path, stats_path = folder / f"{name}.yaml", folder / f"{name}.plan.json", folder / f"{name}.plan-stats.json"
    write_member(doc, task_path)
    out = {"name": name, "summary": doc["summary"]}
    kept = json.loads(stats_path.read_text()) if stats_path.exists() and not replan else {}
    if kept.get("task") == task_path.read_text() and plan_path.exists():  # a refused member is planned again
        out.update(kept["stats"])
        out["plan_reused"] = True
    else:
        stats = _fresh(plan_member, str(task_path), str(plan_path))
        stats_path.write_text(json.dumps({"task": task_path.read_text(), "stats": stats}, indent=1) + "\n")
        out.update(stats)
    print(f"{name}: " + (f"refused: {out['refused']}" if "refused" in out else
                         f"{out['states']} PF-states, SOLGraph {out['solgraph']}, sound {not out['problems']}, "
                         f"plan {out['plan_cpu']:.0f} s CPU, {out['peak_rss_mib']:.0f} MiB"), file=sys.stderr, flush=True)
    if "refused" not in out and trials > 0:
        out["modes"] = _fresh(trials_member, str(task_path), str(plan_path), trials, seed, modes)
        print(f"{name}: " + ", ".join(f"{m} {r['successes']}/{r['trials']}" for m, r in out["modes"].items()),
              file=sys.stderr, flush=True)
        (folder / f"{name}.trials-{seed}-{trials}.json").write_text(json.dumps(out, indent=1, default=str) + "\n")
    return out


def report(results: list[dict], modes: list[str]) -> str:
    from pfplan.report import table

    planned = [r for r in results if "refused" not in r]
    run = [r for r in planned if "modes" in r]
    lines = [f"{len(results)} members: {len(planned)} planned, {len(results) - len(planned)} refused; "
             f"{sum(not r['problems'] for r in planned)} sound of {len(planned)}"]
    lines.append(table([[r["name"], r["summary"], "refused" if "refused" in r else str(r["states"]),
                         "" if "refused" in r else str(r["solgraph"]),
                         "" if "refused" in r else ("yes" if not r["problems"] else f"no ({len(r['problems'])})"),
                         f"{r['plan_cpu']:.0f}", f"{r['peak_rss_mib']:.0f}",
                         "" if "refused" in r else str(r["explored"].get("cells", ""))] for r in results],
                       ["member", "summary", "PF-states", "SOLGraph", "sound", "plan CPU s", "peak RSS MiB",
                        "cells labelled"]))
    if run:
        rows = []
        for mode in modes:
            ok = sum(r["modes"][mode]["successes"] for r in run)
            n = sum(r["modes"][mode]["trials"] for r in run)
            worst = min(run, key=lambda r: r["modes"][mode]["successes"] / r["modes"][mode]["trials"])
            wm = worst["modes"][mode]
            fails: dict[str, int] = {}
            for r in run:
                for k, v in r["modes"][mode]["failures"].items():
                    fails[k] = fails.get(k, 0) + v
            rows.append([mode, f"{ok}/{n}", f"{100 * ok / n:.1f}%", f"{worst['name']} {wm['successes']}/{wm['trials']}",
                         json.dumps(fails)])
        lines.append(table(rows, ["mode", "success", "rate", "worst member", "failures"]))
        per = [[r["name"]] + [f"{r['modes'][m]['successes']}/{r['modes'][m]['trials']}" for m in modes] for r in run]
        lines.append(table(per, ["member"] + modes))
        fl = [[r["name"], m, str(f["trial"]), str(f["reason"]), str(f["last_state"])]
              for r in run for m in modes for f in r["modes"][m]["failed"]]
        if fl:
            lines.append(table(fl, ["member", "mode", "trial", "reason", "last PF-state"]))
    for r in results:
        if "refused" in r:
            lines.append(f"refused: {r['name']}: {r['refused']}")
        elif r["problems"]:
            lines.append(f"UNSOUND: {r['name']}: {r['problems'][:5]}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--members", type=int, default=5, help="family members 0 .. N-1 (default 5)")
    ap.add_argument("--only", nargs="*", help="run only these members (names)")
    ap.add_argument("--trials", type=int, default=10, help="trials per member and mode (default 10; 0: plan only)")
    ap.add_argument("--modes", nargs="*", default=list(MODES), choices=list(MODES))
    ap.add_argument("--seed", type=int, default=1, help="family and trial seed (default 1)")
    ap.add_argument("--dir", default="/tmp/fam9", help="where the task and plan files go (default /tmp/fam9)")
    ap.add_argument("--replan", action="store_true", help="plan again even where a plan file of the task is there")
    ap.add_argument("--jobs", type=int, default=1, choices=[1], help="one member at a time (the only choice)")
    ap.add_argument("--json", help="write every member's results here")
    ap.add_argument("--write", metavar="NAME", help="write member NAME's task file to -o and stop")
    ap.add_argument("-o", "--output", help="the YAML file --write writes")
    args = ap.parse_args(argv)

    from pfplan.six_dof_families import family

    docs = family(args.seed, args.members)
    names = [d["name"] for d in docs]
    wanted = [args.write] if args.write else (args.only or names)
    bad = [n for n in wanted if n not in names]
    if bad:
        print(f"name: {bad[0]!r} is not in family({args.seed}, {args.members}); expected one of {', '.join(names)}",
              file=sys.stderr)
        return 2
    if args.write:
        if not args.output:
            print("-o: --write needs the YAML file to write", file=sys.stderr)
            return 2
        doc = docs[names.index(args.write)]
        write_member(doc, Path(args.output))
        print(f"{args.write}: {doc['summary']} -> {args.output}")
        return 0
    t0 = time.perf_counter()
    results = [run_member(d, Path(args.dir), args.trials, args.seed, args.replan, args.modes)
               for d in docs if d["name"] in wanted]
    print(f"six-dof square-peg family, seed {args.seed}, {args.trials} trials per member and mode, "
          f"{time.perf_counter() - t0:.0f} s")
    print(report(results, args.modes))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps({"seed": args.seed, "trials": args.trials, "members": results},
                                              indent=1, default=str) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
