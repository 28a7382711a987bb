"""Readable terminal text for what the planner found (returned as strings; no printing)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pfplan.geometry import scale_length
from pfplan.goals import describe
from pfplan.operator_sets import arcs_deg
from pfplan.pipeline import Analysis
from pfplan.solution import Solution
from pfplan.spec import Task


def table(rows: list[list[str]], header: list[str]) -> str:
    """A plain left-aligned text table."""
    cols = [header] + rows
    width = [max(len(str(r[i])) for r in cols) for i in range(len(header))]
    line = lambda r: "  ".join(str(c).ljust(w) for c, w in zip(r, width)).rstrip()  # noqa: E731
    return "\n".join([line(header), line(["-" * w for w in width])] + [line(r) for r in rows])


def describe_task(task: Task) -> str:
    """What a task file describes (``pfplan check``)."""
    u = task.uncertainty
    lines = [f"{task.name}: {task.summary}" if task.summary else task.name,
             f"  dofs        {' '.join(task.dofs)}  (scale length L = {scale_length(task) * 1000:.1f} mm)",
             f"  moving      {task.moving.name} ({task.moving.shape} "
             f"{Path(task.moving.file).name if task.moving.file else list(task.moving.size or task.moving.vertices[:1])})",
             "  environment " + ", ".join(f"{p.name} ({p.shape})" for p in task.environment),
             "  workspace   " + ", ".join(f"{d} [{lo:g}, {hi:g}]" for d, (lo, hi) in zip(task.dofs, task.workspace)),
             f"  start       {list(task.start.configuration)} +- {list(task.start.spread)}",
             f"  goal        {describe(task)}",
             f"  uncertainty position +-{list(u.position)}, force magnitude {u.force_magnitude:g} N, "
             f"force angle {np.degrees(u.force_angle):.1f} deg",
             f"  friction    {task.friction:g}"]
    return "\n".join(lines)


#: fillet lines ``check`` prints per mesh before it sums up the rest
MAX_FILLET_LINES = 12


def describe_meshes(task: Task) -> str:
    """Each mesh part: bounds, triangles, watertightness and its convex pieces (reads the files;
    the decomposition comes from the on-disk cache when it is there)."""
    from pfplan.geometry import mesh_decomposition, mesh_info

    lines = []
    for part in (task.moving, *task.environment):
        if part.shape != "mesh":
            continue
        info = mesh_info(part)
        dec = mesh_decomposition(part, task.planning.mesh_tolerance)
        lo, hi = info.bounds * 1000
        lines.append(f"  mesh        {part.name}: {part.file} (scale {part.scale:g}), bounds "
                     f"[{', '.join(f'{v:.2f}' for v in lo)}] .. [{', '.join(f'{v:.2f}' for v in hi)}] mm, "
                     f"{info.file_triangles or len(info.triangles)} triangles, {'watertight' if info.watertight else 'NOT watertight' + (' (holes filled)' if info.repaired else '')}, "
                     f"{'convex' if info.convex else 'not convex'}")
        if part.fillet_tolerance and not info.fillets:
            lines.append(f"              fillets: no face narrower than the fillet tolerance "
                         f"{part.fillet_tolerance * 1e3:.3g} mm")
        if info.fillets:
            merged = [f for f in info.fillets if f.merged]
            lines.append(f"              fillets (tolerance {part.fillet_tolerance * 1e3:.3g} mm): {len(merged)} of "
                         f"{len(info.fillets)} merged into sharp edges, {len(info.triangles)} triangles left")
            shown = info.fillets if len(info.fillets) <= MAX_FILLET_LINES else info.fillets[:MAX_FILLET_LINES - 1]
            lines += [f"              {f.describe()}" for f in shown]
            if len(shown) < len(info.fillets):
                rest = info.fillets[len(shown):]
                lines.append(f"              ... and {len(rest)} more ({sum(f.merged for f in rest)} merged)")
        lines.append(f"              {len(dec.pieces)} convex piece{'s' if len(dec.pieces) != 1 else ''} "
                     f"({dec.method}{', cached' if dec.cached else f', {dec.seconds:.2f} s'}), standing at most "
                     f"{dec.deviation * 1e6:.3g} um out of the mesh (tolerance {task.planning.mesh_tolerance * 1e6:.3g} um)")
        for k, p in enumerate(dec.pieces):
            lo, hi = p.min(axis=0) * 1000, p.max(axis=0) * 1000
            lines.append(f"              piece {k}: {len(p)} vertices, [{', '.join(f'{v:.2f}' for v in lo)}] .. "
                         f"[{', '.join(f'{v:.2f}' for v in hi)}] mm")
    return "\n".join(lines)


def _direction(an: Analysis, v: np.ndarray) -> str:
    if an.task.n == 2:
        return f"{np.degrees(np.arctan2(v[1], v[0])) % 360:.1f}°"
    return "[" + " ".join(f"{x:+.2f}" for x in v) + "]"


def _range(an: Analysis, mask: np.ndarray, margin: float) -> str:
    if an.task.n == 2:
        return " ∪ ".join(f"[{a:.1f}°, {b:.1f}°]" for a, b in arcs_deg(an.partition.dirs, mask))
    return f"{int(mask.sum())} dirs, margin {np.degrees(margin):.1f}°"


def describe_partition(an: Analysis) -> str:
    """C-surfaces, formations, PF-states and CGraph size."""
    cs, part = an.cs, an.partition
    rows = [[s.letter, s.part_name, "(" + ", ".join(f"{x:+.3f}" for x in s.normal) + ")", str(len(s.points))]
            for s in cs.surfaces]
    out = ["C-surfaces:", table(rows, ["surface", "part", "normal (scaled)", "samples"])]
    forms = [h for h in cs.hypotheses if len(h.surfaces) > 1]
    if forms:
        out.append("formations: " + ", ".join(f"{h.name} ({'convex' if h.convex else 'concave'})" for h in forms))
    nulls = sum(s.null_force for s in part.states)
    out.append(f"PF-states: {len(part.states)} ({nulls} null-force, {len(part.states) - nulls} force): "
               + " ".join(part.names))
    out.append(f"CGraph: {an.cgraph.number_of_nodes()} states, {an.cgraph.number_of_edges()} edges")
    return "\n".join(out)


def describe_solution(an: Analysis, sol: Solution) -> str:
    """SOLGraph with each state's operator, loops and the common operator."""
    part = an.partition
    succ = {}
    for a, b in sol.transitions:
        succ.setdefault(a, []).append(b)
    rows = []
    for name in sol.states:
        s = part.state(name)
        hyps = " ".join(part.hypothesis_names(s))
        if name in sol.operators:
            op = sol.operators[name]
            rows.append([name, hyps, _direction(an, op.central), _range(an, op.mask, op.margin),
                         " ".join(succ.get(name, []))])
        else:
            rows.append([name, hyps, "goal", "", ""])
    out = [f"SOLGraph from {' '.join(sol.initial)}: {len(sol.states)} states, {len(sol.transitions)} transitions",
           table(rows, ["state", "hypotheses", "central", "operator range", "successors"])]
    if sol.loops:
        out.append("loops: " + "; ".join(f"{' -> '.join(lp.states)} ({lp.kind})" for lp in sol.loops))
    else:
        out.append("loops: none")
    if sol.common is not None:
        out.append(f"common operator: {_direction(an, sol.common.central)} "
                   f"{_range(an, sol.common.mask, sol.common.margin)}: one command solves the task from every state")
    else:
        out.append("common operator: none (the states need different commands)")
    return "\n".join(out)


def results_table(results: list[dict]) -> str:
    """One line per results document (:func:`pfplan.trials.summarise`): success, time, force, failures."""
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


def _sweep_text(point: dict | None) -> str:
    return "-" if not point else " ".join(f"{k}={v:g}" for k, v in point.items())


def comparison_table(doc: dict) -> str:
    """The rows and paired tests of a ``compare`` document (:func:`models.comparison.run_comparison`)."""
    sweeping = doc.get("sweep") is not None
    rows = []
    for r in doc["rows"]:
        t, f = r["time_to_goal"], r["peak_force"]
        lo, hi = r["ci"]
        rows.append(([_sweep_text(r["sweep"])] if sweeping else [])
                    + [r["mode"], f"{r['successes']}/{r['trials']}", f"{100 * r['success_rate']:.0f}%",
                       f"[{100 * lo:.0f}%, {100 * hi:.0f}%]",
                       "-" if t["mean"] is None else f"{t['mean']:.2f} / {t['p95']:.2f}",
                       "-" if f["mean"] is None else f"{f['mean']:.1f} / {f['max']:.1f}", str(r["replans"]),
                       " ".join(f"{k}:{v}" for k, v in r["failures"].items()) or "-"])
    head = ((["sweep"] if sweeping else []) + ["mode", "success", "rate", "95% CI (Wilson)",
                                               "time to goal mean/p95 (s)", "peak force mean/max (N)", "replans",
                                               "failures"])
    out = [f"{doc['task']}: {doc['trials']} paired trials per mode, seed {doc['seed']}", table(rows, head)]
    if doc["pairs"]:
        prs = [([_sweep_text(p["sweep"])] if sweeping else [])
               + [f"{p['a']} vs {p['b']}", str(p["only_a"]), str(p["only_b"]), f"{p['p_value']:.3g}"]
               for p in doc["pairs"]]
        out += ["McNemar's exact test on the paired outcomes (only a / only b: trials only that one succeeded):",
                table(prs, (["sweep"] if sweeping else []) + ["a vs b", "only a", "only b", "p-value"])]
    return "\n".join(out)
