"""Loop findings in polynomial time: interlocking-cycle graphs, and a 3-dof task with over 100 states.

    .venv/bin/python bench/loops.py [--skip-task]

Part 1 times :func:`pfplan.loops.find_loops` (strongly connected components) on graphs of
interlocking cycles (a ring with random chords) and on lattices with exponentially many
paths, and, as the baseline in the same run, the simple-cycle enumeration the planner used
before (kept here verbatim, capped at 200 cycles as it was), stopped after 10 s. Part 2 plans a
3-dof cube lowered into a square pocket narrower than its position uncertainty allows to
aim for (the task of issue 7), and reports its states, CGraph edges, SOLGraph, loops and
the time of each stage.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def old_simple_cycles(edges, order, limit, deadline):
    """The earlier enumerator (planner.py before issue 7), with a wall-clock deadline."""
    succ = {}
    for a, b in edges:
        succ.setdefault(a, []).append(b)
    for a in succ:
        succ[a].sort(key=order.get)
    out = []
    steps = 0
    for start in sorted(succ, key=order.get):
        rank = order[start]
        stack = [(start, iter(succ.get(start, [])))]
        path, on_path = [start], {start}
        while stack and len(out) < limit:
            steps += 1
            if steps % 10000 == 0 and time.perf_counter() > deadline:
                return out, False
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                stack.pop()
                on_path.discard(path.pop())
                continue
            if nxt == start:
                out.append(list(path))
            elif nxt not in on_path and order[nxt] > rank:
                stack.append((nxt, iter(succ.get(nxt, []))))
                path.append(nxt)
                on_path.add(nxt)
        if len(out) >= limit:
            break
    return out, True


def _row(label, edges, central, order):
    """Time both methods on one graph; a table row."""
    from pfplan.loops import find_loops

    t0 = time.perf_counter()
    found = find_loops(edges, central, order)
    t_new = time.perf_counter() - t0
    t0 = time.perf_counter()
    cycles, done = old_simple_cycles(edges, order, 200, t0 + 10.0)
    t_old = time.perf_counter() - t0
    return [label, str(len(edges)), f"{1e3 * t_new:.1f} ms", str(len(found)),
            f"{t_old:.2f} s" + ("" if done else " (stopped)"), str(len(cycles))]


def graphs():
    rows = []
    rng = np.random.default_rng(0)
    for n in (10, 20, 40, 80, 160):
        names = [f"s{k}" for k in range(n)]
        order = {s: k for k, s in enumerate(names)}
        # interlocking cycles: a ring plus random chords, about 4 out-edges per state
        edges = {(names[k], names[(k + 1) % n]) for k in range(n)}
        for _ in range(3 * n):
            a, b = rng.integers(0, n, 2)
            if a != b:
                edges.add((names[a], names[b]))
        edges = sorted(edges)
        ang = rng.uniform(0, 2 * np.pi, n)
        central = {s: np.array([np.cos(a), np.sin(a)]) for s, a in zip(names, ang)}
        rows.append(_row(str(n), edges, central, order))
    # many paths, few cycles: a lattice of layers two states wide (each state leads to both of
    # the next layer), closed by a two-state loop at the end, as a plan's branches fan out
    for k in (10, 14, 18, 22):
        names = [f"s{j}_{i}" for j in range(k) for i in range(2)] + ["end_a", "end_b"]
        order = {s: r for r, s in enumerate(names)}
        edges = [(f"s{j}_{i}", f"s{j + 1}_{m}") for j in range(k - 1) for i in range(2) for m in range(2)]
        edges += [(f"s{k - 1}_{i}", "end_a") for i in range(2)] + [("end_a", "end_b"), ("end_b", "end_a")]
        central = {s: np.array([0.0, -1.0]) for s in names}
        central["end_b"] = np.array([0.0, 1.0])
        rows.append(_row(f"{len(names)} (lattice)", edges, central, order))
    return rows


def pocket_task():
    """A 20 mm cube into a 21 mm square pocket, 8 mm deep, position known to +-1.5 mm."""
    w, gap, depth = 0.020, 0.001, 0.008
    half = (w + gap) / 2
    outer = 0.03
    env = [
        {"name": "bottom", "shape": "box", "size": [2 * outer, 2 * outer, 0.01], "position": [0, 0, -depth - 0.005]},
        {"name": "west", "shape": "box", "size": [outer - half, 2 * outer, depth],
         "position": [-(half + outer) / 2, 0, -depth / 2]},
        {"name": "east", "shape": "box", "size": [outer - half, 2 * outer, depth],
         "position": [(half + outer) / 2, 0, -depth / 2]},
        {"name": "south", "shape": "box", "size": [2 * half, outer - half, depth],
         "position": [0, -(half + outer) / 2, -depth / 2]},
        {"name": "north", "shape": "box", "size": [2 * half, outer - half, depth],
         "position": [0, (half + outer) / 2, -depth / 2]},
    ]
    return {
        "name": "cube-pocket-3d", "dofs": ["x", "y", "z"],
        "moving": {"name": "cube", "shape": "box", "size": [w, w, w], "position": [0, 0, w / 2]},
        "environment": env,
        "workspace": {"x": [-0.005, 0.005], "y": [-0.005, 0.005], "z": [-0.0095, 0.004]},
        "start": {"configuration": [0.0, 0.0, 0.002], "spread": [0.0, 0.0, 0.0]},
        "goal": {"contacts": ["bottom"]},
        "uncertainty": {"position": [0.0015, 0.0015, 0.0015], "force_magnitude": 0.5, "force_angle": 0.15},
        "planning": {"resolution": 0.5, "surface_step": 0.44},  # 3 samples across the 1 mm gap
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--skip-task", action="store_true", help="only the graphs (part 1)")
    args = ap.parse_args(argv)
    from pfplan.report import table

    print(table(graphs(), ["states", "edges", "find_loops", "findings", "old enumeration", "cycles listed"]))
    if args.skip_task:
        return 0
    from pfplan.pipeline import analyse, solve
    from pfplan.solution import soundness
    from pfplan.spec import task_from_dict

    t0 = time.perf_counter()
    an = analyse(task_from_dict(pocket_task()))
    sol = solve(an)
    total = time.perf_counter() - t0
    rep = [lp for lp in sol.loops if lp.kind == "repetitive"]
    print(f"cube-pocket-3d: {len(an.partition.states)} PF-states, {an.cgraph.number_of_edges()} CGraph edges, "
          f"SOLGraph {len(sol.states)} states / {len(sol.transitions)} transitions, {len(sol.loops)} loop findings "
          f"({len(rep)} repetitive), sound: {soundness(an.space, sol) == []}; "
          + ", ".join(f"{k} {v:.1f} s" for k, v in an.timings.items()) + f"; total {total:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
