"""What differs between a task's dense and on-demand analyses (states, CGraph), sorted by cause.

Both analyses are reduced to names that do not depend on lettering: each C-surface by its feature pair
(``part:moving-env``, as ``tests/test_rotation_partition.py`` names them), each hypothesis by the sorted
feature pairs of its surfaces, each SP by its label (the sorted hypothesis names), each PF-state by its SP
label and its force label (``null`` for the null state), each CGraph edge by its two states. The
differences are printed by cause:

1. lettering: whether the two methods give the same letter to the same feature pair (the slow test
   ``test_on_demand_states_equal_the_dense_ones_with_a_rotation`` filters the dense states by the on-demand
   state names, which is meaningful only then);
2. hypotheses (feature-pair sets) in one method only;
3. SP labels in one method only, or held by a different number of SPs;
4. for the SP labels both hold by one SP: force states (force labels) in one only;
5. CGraph edges in one only (between states both have, then with a state of one only);
6. with the states of one SP and one force label merged (:func:`pfplan.partition_census.quotient`), whether
   the two CGraphs are isomorphic (same SP label, force label, goal on each node).

``--closure`` names each hypothesis by every contact that holds on all of its set
(:func:`pfplan.partition_census.closures`): hypotheses of one set get one name. In the printout each feature
pair is shortened to the letter the first analysis gives it (a legend in section 1).

The two sides can come from different code: ``--save FILE --method M`` writes one method's summary as
JSON (run it with the ``PYTHONPATH`` of the branch wanted), ``--compare A.json B.json`` compares two
summaries. Without them both methods are run here. No random draw.

    PYTHONPATH=. .venv/bin/python bench/on_demand_vs_dense.py tests/data/rotation/block_corner_rz.yaml
    PYTHONPATH=../other .venv/bin/python bench/on_demand_vs_dense.py TASK --method dense --save dense.json
    PYTHONPATH=. .venv/bin/python bench/on_demand_vs_dense.py TASK --method on-demand --save mine.json
    .venv/bin/python bench/on_demand_vs_dense.py --compare dense.json mine.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from collections import Counter
from importlib.util import module_from_spec, spec_from_file_location
from pathlib import Path

# this branch's census module, by path: the analyses may come from another branch's package (PYTHONPATH)
_spec = spec_from_file_location("partition_census",
                                Path(__file__).resolve().parents[1] / "pfplan" / "partition_census.py")
census = module_from_spec(_spec)
_spec.loader.exec_module(census)
quotient, same_graph, summary = census.quotient, census.same_graph, census.summary

def _state_keys(sm: dict) -> dict:
    """State name -> a lettering-free key: (SP label, force label), with the SP's rank among the SPs of
    that label when several hold it (``#k``: ordered by SP index, so not comparable across methods)."""
    by_label: dict = {}
    for s in sm["states"].values():
        by_label.setdefault(s["label"], set()).add(s["sp"])
    out = {}
    for name, s in sm["states"].items():
        sps = sorted(by_label[s["label"]])
        tag = "" if len(sps) == 1 else f"#{sps.index(s['sp'])}"
        out[name] = (s["label"] + tag, s["force"])
    return out


_LEGEND: dict = {}


def _h(name: str) -> str:
    """A hypothesis name (feature pairs joined by ``+``) in the legend's letters."""
    return name if name == "free" else "".join(sorted(_LEGEND.get(f, "?" + f) for f in name.split("+")))


def _label(label: str) -> str:
    tag = ""
    if "#" in label:
        label, tag = label.split("#")
        tag = "#" + tag
    return " ".join(_h(x) for x in label.split("&")) + tag


def _force(force: str) -> str:
    return force if force == "null" else " ".join(_h(x) for x in force.split("|"))


def _short(key) -> str:
    label, force = key
    return f"[{_label(label)}] {_force(force)}"


def compare(a: dict, b: dict, out=sys.stdout, limit: int = 40) -> dict:
    """Print the differences of two summaries by cause; return their counts."""
    na, nb = a["method"], b["method"]
    p = lambda *x: print(*x, file=out)  # noqa: E731
    counts = {}
    p(f"{na}: {len(a['states'])} states, {len(a['edges'])} edges, {len(a['sps'])} SPs, {len(a['hypotheses'])} "
      f"hypotheses;  {nb}: {len(b['states'])} states, {len(b['edges'])} edges, {len(b['sps'])} SPs, "
      f"{len(b['hypotheses'])} hypotheses")
    # 1. lettering
    la, lb = a["letters"], b["letters"]
    _LEGEND.clear()
    _LEGEND.update({f: k for k, f in la.items()})
    same = {k for k in la if lb.get(k) == la[k]}
    p(f"\n1. lettering: {len(same)} of {len(la)} / {len(lb)} letters name the same feature pair (below: the "
      f"{na} letters)")
    for k in sorted(set(la) | set(lb)):
        mark = "" if k in same else "   <- differs"
        p(f"   {k}: {la.get(k, '-'):28s} {lb.get(k, '-'):28s}{mark}")
    counts["letters_differ"] = len(set(la) | set(lb)) - len(same)
    # 2. hypotheses
    ha, hb = set(a["hypotheses"]), set(b["hypotheses"])
    p(f"\n2. hypotheses: {len(ha & hb)} in both; {len(ha - hb)} in {na} only; {len(hb - ha)} in {nb} only")
    for h in sorted(ha - hb, key=lambda x: (x.count("+"), x)):
        p(f"   {na} only: {_h(h)}  ({h})")
    for h in sorted(hb - ha, key=lambda x: (x.count("+"), x)):
        p(f"   {nb} only: {_h(h)}  ({h})")
    counts["hypotheses_only"] = (len(ha - hb), len(hb - ha))
    # 3. SP labels
    ca = Counter("&".join(s) for s in a["sps"])
    cb = Counter("&".join(s) for s in b["sps"])
    diff = sorted(k for k in set(ca) | set(cb) if ca[k] != cb[k])
    p(f"\n3. SP labels: {len(set(ca) & set(cb))} in both; {sum(1 for k in diff if not cb[k])} in {na} only, "
      f"{sum(1 for k in diff if not ca[k])} in {nb} only, {sum(1 for k in diff if ca[k] and cb[k])} held by a "
      f"different number of SPs")
    for k in diff[:limit]:
        p(f"   {ca[k]} / {cb[k]} SPs: [{_label(k)}]")
    counts["sp_labels_differ"] = len(diff)
    # 4. force states of the SP labels held by one SP in both
    ka, kb = _state_keys(a), _state_keys(b)
    fa = Counter(ka.values())
    fb = Counter(kb.values())
    single = {k for k in ca if ca[k] == 1 and cb[k] == 1}
    rows = [(k, f) for (k, f) in set(fa) | set(fb) if k in single and fa[(k, f)] != fb[(k, f)]]
    p(f"\n4. force states in the {len(single)} SP labels both hold by one SP: {len(rows)} differ")
    for k, f in sorted(rows)[:limit]:
        p(f"   {fa[(k, f)]} / {fb[(k, f)]}: [{_label(k)}] {_force(f)}")
    counts["force_states_differ"] = len(rows)
    # 5. CGraph edges
    ea = Counter(tuple(sorted((ka[x], ka[y]))) for x, y in a["edges"])
    eb = Counter(tuple(sorted((kb[x], kb[y]))) for x, y in b["edges"])
    both_states = set(fa) & set(fb)
    only_a = [e for e in ea if e not in eb]
    only_b = [e for e in eb if e not in ea]
    inner = lambda es: [e for e in es if e[0] in both_states and e[1] in both_states]  # noqa: E731
    p(f"\n5. CGraph edges: {len(set(ea) & set(eb))} in both; {na} only {len(only_a)} ({len(inner(only_a))} between "
      f"states both have), {nb} only {len(only_b)} ({len(inner(only_b))} between states both have)")
    for tag, es in ((na, inner(only_a)), (nb, inner(only_b))):
        for e in sorted(es)[:limit]:
            p(f"   {tag} only: {_short(e[0])}  --  {_short(e[1])}")
    counts["edges_only"] = (len(only_a), len(only_b))
    counts["edges_only_between_common_states"] = (len(inner(only_a)), len(inner(only_b)))
    # 6. the states of one SP with one force label (one per set, by closure names) as one state
    ga, gb = quotient(a), quotient(b)
    iso = same_graph(ga, gb)
    p(f"\n6. states of one SP and one force label merged: {na} {ga.number_of_nodes()} states / "
      f"{ga.number_of_edges()} edges, {nb} {gb.number_of_nodes()} / {gb.number_of_edges()}; isomorphic: {iso}")
    counts["merged"] = (ga.number_of_nodes(), ga.number_of_edges(), gb.number_of_nodes(), gb.number_of_edges(), iso)
    return counts


def run(task_path: str, method: str, resolution: float | None = None) -> dict:
    """One method's analysis of a task: its summaries by plain and by closure names, and its CPU time."""
    from pfplan.pipeline import analyse
    from pfplan.spec import load_task

    task = load_task(task_path)
    task = dataclasses.replace(task, planning=dataclasses.replace(task.planning, method=method))
    t0 = time.process_time()
    an = analyse(task, resolution)
    cpu = time.process_time() - t0
    return {"plain": summary(an), "closure": summary(an, True), "cpu_s": cpu}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("task", nargs="?")
    ap.add_argument("--method", choices=["dense", "on-demand"], help="run one method only (with --save)")
    ap.add_argument("--resolution", type=float, default=None, help="grid cell in U (default: the task's)")
    ap.add_argument("--closure", action="store_true",
                    help="name each hypothesis by the contacts that hold on all of its set (one name per set)")
    ap.add_argument("--save", help="write the summary of --method to this JSON file")
    ap.add_argument("--compare", nargs=2, metavar=("A", "B"), help="compare two saved summaries")
    args = ap.parse_args(argv)
    if args.compare:
        a, b = (json.loads(open(f).read()) for f in args.compare)
        view = "closure" if args.closure else "plain"
        compare(a[view], b[view])
        return 0
    if not args.task:
        ap.error("a task file, or --compare A B")
    if args.method:
        sm = run(args.task, args.method, args.resolution)
        if args.save:
            with open(args.save, "w") as fh:
                json.dump(sm, fh)
        print(f"{args.method}: {len(sm['plain']['states'])} states, {len(sm['plain']['edges'])} edges, "
              f"CPU {sm['cpu_s']:.1f} s")
        return 0
    view = "closure" if args.closure else "plain"
    compare(run(args.task, "dense", args.resolution)[view], run(args.task, "on-demand", args.resolution)[view])
    return 0


if __name__ == "__main__":
    sys.exit(main())
