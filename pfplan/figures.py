"""Pictures of the partition and the graphs (matplotlib, imported only here).

``draw_graphs`` writes one PNG of three panels:

* the SP map of the measured configurations in millimetres, one colour per SP with a
  legend, the C-surfaces' samples in black, labels only where they do not overlap, and an
  inset around the goal when the goal's SPs are small against the workspace; for 3 dof a
  slice through the goal along the third dof;
* the CGraph and the SOLGraph in layers (:func:`layered_layout`): the initial states on
  top, the goal states at the bottom, every other state at its graph distance from the
  initial states, evenly spaced in its layer (so no two nodes overlap) and ordered to
  shorten the edges.

``draw_comparison`` writes the chart of ``pfplan compare --figure`` (success rates with intervals).
"""

from __future__ import annotations

from pathlib import Path

import networkx as nx
import numpy as np

from pfplan.pipeline import Analysis
from pfplan.solution import Solution

#: the free SP's colour, and the palette of the others (RGB 0..1)
FREE_RGB = (0.86, 0.91, 0.97)
PALETTE = [(0.90, 0.25, 0.20), (0.20, 0.55, 0.90), (0.25, 0.75, 0.30), (0.95, 0.65, 0.10),
           (0.60, 0.35, 0.80), (0.10, 0.75, 0.75), (0.90, 0.40, 0.70), (0.55, 0.40, 0.20),
           (0.45, 0.60, 0.10), (0.85, 0.15, 0.50), (0.40, 0.40, 0.40), (0.70, 0.70, 0.20)]


def save_figure(fig, path: str | Path, dpi: int = 110) -> None:
    """Render a matplotlib figure as PNG and write it atomically (:func:`pfplan.outputs.atomic_write`)."""
    import io

    from pfplan.outputs import atomic_write

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    atomic_write(path, buf.getvalue())


def layered_layout(g: nx.Graph, initial: list[str], goals: set[str], sweeps: int = 4) -> dict:
    """Positions ``{node: (x, y)}`` in layers: initial states at y = 0, goals at the lowest y.

    A node's layer is its shortest-path distance from the initial states (along the edges'
    directions in a directed graph); nodes not reached come after the deepest reached
    layer, goals after everything else. Within a layer nodes are one unit apart, centred,
    and ordered by the mean position of their neighbours in the layers above and below
    (a few barycentre sweeps), ties by name, so the layout is deterministic.
    """
    nodes = sorted(g.nodes)
    start = [s for s in initial if s in g] or nodes[:1]
    dist = nx.multi_source_dijkstra_path_length(g, start, weight=lambda u, v, d: 1)
    reached = [d for n, d in dist.items() if n not in goals]
    deepest = max(reached, default=0)
    layer = {}
    for n in nodes:
        if n in goals:
            continue
        layer[n] = dist.get(n, deepest + 1)
    bottom = max(layer.values(), default=-1) + 1
    for n in nodes:
        if n in goals:
            layer[n] = max(bottom, 1) if n not in start else 0
    rows: dict[int, list[str]] = {}
    for n in nodes:
        rows.setdefault(layer[n], []).append(n)
    order = {k: sorted(v) for k, v in rows.items()}
    und = g.to_undirected(as_view=True) if g.is_directed() else g

    def place():
        return {n: i - (len(row) - 1) / 2 for row in order.values() for i, n in enumerate(row)}

    for sweep in range(sweeps):
        x = place()
        keys = sorted(order) if sweep % 2 == 0 else sorted(order, reverse=True)
        for k in keys:
            ref = k - 1 if sweep % 2 == 0 else k + 1

            def bary(n):
                nb = [x[m] for m in und.neighbors(n) if layer[m] == ref]
                return (np.mean(nb) if nb else x[n], n)

            order[k] = sorted(order[k], key=bary)
            x = place()
    x = place()
    return {n: (float(x[n]), -float(layer[n])) for n in nodes}


def _sp_colours(part) -> list:
    out, k = [], 0
    for sp in part.sps:
        if sp.label == 1:  # free space alone
            out.append(FREE_RGB)
        else:
            out.append(PALETTE[k % len(PALETTE)])
            k += 1
    return out


def _sp_image(part, grid: np.ndarray, colours: list) -> np.ndarray:
    """RGBA image (rows = second axis) of an SP index grid (first axis x, second y)."""
    img = np.ones(grid.shape + (4,))
    img[..., 3] = 0.0
    for k, c in enumerate(colours):
        img[grid == k] = (*c, 1.0)
    return np.transpose(img, (1, 0, 2))


def _label_point(mask: np.ndarray) -> tuple[int, ...] | None:
    """Grid index of the most interior cell of a region (None when empty)."""
    from scipy import ndimage

    if not mask.any():
        return None
    depth = ndimage.distance_transform_edt(np.pad(mask, 1))[(slice(1, -1),) * mask.ndim]
    return tuple(np.unravel_index(int(np.argmax(depth)), mask.shape))


def _place_labels(ax, items, fig) -> None:
    """Write labels (x, y, text) that do not overlap one another (greedy, largest regions first)."""
    renderer = fig.canvas.get_renderer()
    taken = []
    for x, y, text in items:
        t = ax.text(x, y, text, ha="center", va="center", fontsize=7,
                    bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.7))
        box = t.get_window_extent(renderer).expanded(1.05, 1.1)
        inside = ax.get_window_extent(renderer)
        if any(box.overlaps(b) for b in taken) or not (inside.x0 <= box.x0 and box.x1 <= inside.x1
                                                        and inside.y0 <= box.y0 and box.y1 <= inside.y1):
            t.remove()
        else:
            taken.append(box)


def goal_window(an: Analysis) -> tuple[np.ndarray, np.ndarray] | None:
    """The (lo, hi) corners (mm, first two dofs) of a zoom on the goal SPs, when they are small
    against the workspace (under 35% of it along both axes); ``None`` otherwise."""
    part, task = an.partition, an.task
    grid = _map_grid(an)[0]
    mask = np.isin(grid, [s.sp for s in part.states if s.goal])
    if not mask.any():
        return None
    idx = np.argwhere(mask)
    U = np.asarray(task.uncertainty.position[:2])
    lo = (part.origin[:2] + idx.min(axis=0) * part.cell[:2] - 2 * U) * 1e3
    hi = (part.origin[:2] + idx.max(axis=0) * part.cell[:2] + 2 * U) * 1e3
    ws = np.asarray(task.workspace, float)[:2] * 1e3
    return (lo, hi) if np.all(hi - lo < 0.35 * (ws[:, 1] - ws[:, 0])) else None


def _map_grid(an: Analysis):
    """The 2-D SP grid drawn (a slice through the goal along the third dof for 3 dof), the
    C-surface samples to draw on it, and the title."""
    part, task = an.partition, an.task
    grid = part.sp_grid
    title = "SPs of measured configurations; C-surface samples in black"
    pts = [s.points for s in an.cs.surfaces]
    if task.n == 3:
        goal_pts = [h.points for h in an.cs.hypotheses if h.surfaces and set(task.goal.contacts) <= h.parts]
        z = float(np.mean(min(goal_pts, key=len)[:, 2])) if goal_pts else float(np.mean(task.workspace[2]))
        k = int(np.clip(np.round((z - part.origin[2]) / part.cell[2]), 0, grid.shape[2] - 1))
        z_cell = part.origin[2] + k * part.cell[2]
        grid = grid[:, :, k]
        # surfaces crossing the slice (not those lying in it), near it
        pts = [s.points[np.abs(s.points[:, 2] - z_cell) <= part.cell[2]] for s in an.cs.surfaces
               if abs(s.normal[2]) < 0.9]
        title = (f"SPs in the slice {task.dofs[2]} = {z_cell * 1e3:.2f} mm (through the goal);\n"
                 "C-surfaces crossing it in black")
    return grid, pts, title


def _sp_map(ax, an: Analysis, fig, zoom=None) -> None:
    """The SP map panel (2 dof, or a slice of 3 dof through the goal); ``zoom``: an axes for
    the goal window (:func:`goal_window`)."""
    from matplotlib.patches import Patch

    part, task = an.partition, an.task
    names = [sp.name or "OO" for sp in part.sps]
    colours = _sp_colours(part)
    ws = np.asarray(task.workspace, float) * 1e3  # mm
    goal_sps = {s.sp for s in part.states if s.goal}
    grid, pts, title = _map_grid(an)
    extent = [ws[0, 0], ws[0, 1], ws[1, 0], ws[1, 1]]
    present = sorted(set(np.unique(grid).tolist()) - {-1})
    anchors = []
    for k in sorted(present, key=lambda k: -np.sum(grid == k)):
        c = _label_point(grid == k)
        anchors.append(((part.origin[0] + c[0] * part.cell[0]) * 1e3, (part.origin[1] + c[1] * part.cell[1]) * 1e3,
                        names[k]))

    def draw(a, window=None):
        a.imshow(_sp_image(part, grid, colours), origin="lower", extent=extent, interpolation="nearest",
                 aspect="equal")
        for p in pts:
            if len(p):
                a.plot(p[:, 0] * 1e3, p[:, 1] * 1e3, ".", ms=1, color="k")
        a.set_xlabel(f"{task.dofs[0]} measured (mm)", fontsize=8)
        a.set_ylabel(f"{task.dofs[1]} measured (mm)", fontsize=8)
        a.tick_params(labelsize=7)
        if window is not None:
            a.set_xlim(window[0][0], window[1][0])
            a.set_ylim(window[0][1], window[1][1])
        fig.canvas.draw()  # so that label boxes are measured in the final axes
        lo, hi = (a.get_xlim(), a.get_ylim())
        _place_labels(a, [(x, y, t) for x, y, t in anchors if lo[0] <= x <= lo[1] and hi[0] <= y <= hi[1]], fig)

    draw(ax)
    ax.set_title(title, fontsize=9)
    handles = [Patch(facecolor=colours[k], edgecolor="0.5", label=names[k] + (" (goal)" if k in goal_sps else ""))
               for k in present]
    ax.legend(handles=handles, title="SP", fontsize=7, title_fontsize=8, loc="upper left",
              bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, ncol=1 if len(handles) <= 14 else 2)
    window = goal_window(an)
    if zoom is not None and window is not None:
        draw(zoom, window)
        zoom.set_title("around the goal (the box in the map above)", fontsize=8)
        from matplotlib.patches import Rectangle

        ax.add_patch(Rectangle(window[0], *(window[1] - window[0]), fill=False, ec="0.2", lw=1.0, ls="--"))


def node_size(g: nx.Graph) -> float:
    """Marker area (points²) of the graph panels: a circle that holds the longest state name."""
    longest = max((len(str(n)) for n in g.nodes), default=2)
    return float(max(26.0, 4.1 * longest + 6.0) ** 2)


#: the widest a graph panel is drawn (inches): past it the nodes shrink to fit and lose their labels
#: (1,042 states of a user's x y rz peg made a PNG 56,529 pixels wide, 1,113 states 77,022)
MAX_PANEL_INCHES = 24.0


def _graph_panel(ax, g: nx.Graph, pos: dict, colours: list, title: str, directed: bool,
                 inches: float | None = None) -> None:
    """Draw a layered graph on ``ax``; ``inches``, the panel's width, when it was capped at
    :data:`MAX_PANEL_INCHES` (the nodes are then drawn as small unlabelled dots that fit)."""
    layers = {}
    for n, (x, y) in pos.items():
        layers.setdefault(y, []).append(x)
    width = max(len(v) for v in layers.values())
    size = node_size(g)
    if inches is not None:
        fit = 0.8 * inches * 72.0 / (width + 1)  # points a layout unit spans, less a gap
        if fit ** 2 < size:
            size = max(fit, 2.0) ** 2
            title += "\n(too many states to label: `pfplan plan` lists them)"
    nx.draw_networkx_nodes(g, pos=pos, ax=ax, node_color=colours, node_size=size, edgecolors="0.2", linewidths=0.5)
    if size >= node_size(g):
        nx.draw_networkx_labels(g, pos=pos, ax=ax, font_size=6.5)
    down = [(u, v) for u, v in g.edges if pos[u][1] != pos[v][1]]
    flat = [(u, v) for u, v in g.edges if pos[u][1] == pos[v][1]]
    kw = dict(arrows=True, arrowsize=10, node_size=size, width=0.8, edge_color="0.35") if directed else dict(
        width=0.7, edge_color="0.5", node_size=size)
    nx.draw_networkx_edges(g, pos=pos, ax=ax, edgelist=down, **kw,
                           **({"connectionstyle": "arc3,rad=0.08"} if directed else {}))
    if flat:
        nx.draw_networkx_edges(g, pos=pos, ax=ax, edgelist=flat, **dict(kw, arrows=True, arrowstyle="-|>" if directed
                                                                         else "-"),
                               connectionstyle="arc3,rad=0.35")
    ax.set_xlim(-(width + 1) / 2, (width + 1) / 2)
    ys = [y for _, y in pos.values()]
    ax.set_ylim(min(ys) - 1.0, max(ys) + 0.6)
    ax.set_title(title, fontsize=9)
    ax.axis("off")


def draw_graphs(an: Analysis, sol: Solution | None, path: str | Path) -> None:
    """Write a PNG: the SP map (2 dof; a slice through the goal for 3), the CGraph and the SOLGraph."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    part = an.partition
    goal = {s.name for s in part.states if s.goal}
    initial = list(sol.initial) if sol is not None else an.space.initial_states()
    cpos = layered_layout(an.cgraph, initial, goal)
    graphs = [cpos]
    if sol is not None:
        g = sol.graph()
        spos = layered_layout(g, initial, goal)
        graphs.append(spos)

    def extent(pos):
        rows = {}
        for x, y in pos.values():
            rows[y] = rows.get(y, 0) + 1
        return max(rows.values()), len(rows)

    per_node = max(0.75, 1.5 * np.sqrt(node_size(an.cgraph)) / 72)  # inches per node in a layer
    wanted = [max(5.0, per_node * extent(p)[0] + 1) for p in graphs]
    widths = [min(w, MAX_PANEL_INCHES) for w in wanted]
    capped = [w if w < want else None for w, want in zip(widths, wanted)]
    height = max(6.0, max(0.8 * extent(p)[1] + 1.5 for p in graphs))
    map_w = 7.0 if part.task.n in (2, 3) else 4
    window = goal_window(an) if part.task.n in (2, 3) else None
    fig = plt.figure(figsize=(map_w + 1.2 + sum(widths), height))
    gs = fig.add_gridspec(2, 1 + len(graphs), width_ratios=[map_w + 1.2] + widths,
                          height_ratios=[1.0, 1.0] if window is not None else [1.0, 0.0001])
    map_ax = fig.add_subplot(gs[0, 0] if window is not None else gs[:, 0])
    zoom_ax = fig.add_subplot(gs[1, 0]) if window is not None else None
    axes = [map_ax] + [fig.add_subplot(gs[:, 1 + i]) for i in range(len(graphs))]
    if part.task.n in (2, 3):
        _sp_map(map_ax, an, fig, zoom_ax)
    else:
        map_ax.axis("off")
        map_ax.text(0.5, 0.5, f"{part.task.n}-dof SP map: see `pfplan view`", ha="center")
    ccol = ["tab:green" if n in goal else ("tab:blue" if part.state(n).null_force else "tab:orange")
            for n in an.cgraph.nodes]
    _graph_panel(axes[1], an.cgraph, cpos, ccol,
                 f"CGraph: {an.cgraph.number_of_nodes()} states, {an.cgraph.number_of_edges()} edges\n"
                 "layers by distance from the initial states; goals at the bottom", directed=False,
                 inches=capped[0])
    axes[1].legend(handles=[Patch(color="tab:blue", label="null-force state"),
                            Patch(color="tab:orange", label="force state"), Patch(color="tab:green", label="goal")],
                   fontsize=7, loc="upper left", frameon=False)
    if sol is not None:
        scol = ["tab:green" if n in goal else ("tab:red" if n in sol.initial else "0.75") for n in g.nodes]
        _graph_panel(axes[2], g, spos, scol,
                     f"SOLGraph: {len(sol.states)} states, {len(sol.transitions)} transitions\n"
                     "initial states on top, goals at the bottom", directed=True, inches=capped[1])
        axes[2].legend(handles=[Patch(color="tab:red", label="initial"), Patch(color="0.75", label="on the way"),
                                Patch(color="tab:green", label="goal")], fontsize=7, loc="upper left",
                       frameon=False)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def draw_comparison(doc: dict, path: str | Path) -> None:
    """Write the PNG of ``pfplan compare --figure``: each mode's success rate with its 95 %
    Wilson interval, and its mean time to goal (p95 as a tick); against the sweep variable
    when the document sweeps one (:func:`models.comparison.run_comparison`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    modes = list(dict.fromkeys(r["mode"] for r in doc["rows"]))
    colours = {m: PALETTE[k % len(PALETTE)] for k, m in enumerate(modes)}
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    sweep = doc.get("sweep")
    if sweep is None:
        xs = np.arange(len(modes))
        for x, r in zip(xs, doc["rows"]):
            lo, hi = r["ci"]
            rate = r["success_rate"]
            axes[0].bar(x, 100 * rate, color=colours[r["mode"]], alpha=0.8)
            axes[0].errorbar(x, 100 * rate, yerr=[[100 * (rate - lo)], [100 * (hi - rate)]], color="k", capsize=5)
            t = r["time_to_goal"]
            if t["mean"] is None:
                axes[1].text(x, 0, "none\nreached", ha="center", va="bottom", fontsize=8)
            else:
                axes[1].bar(x, t["mean"], color=colours[r["mode"]], alpha=0.8)
                axes[1].plot([x - 0.3, x + 0.3], [t["p95"]] * 2, color="k")
        for ax in axes:
            ax.set_xticks(xs, modes, rotation=15)
    else:
        values = sweep["values"]
        pos = {v: k for k, v in enumerate(values)}
        width = 0.8 / max(len(modes), 1)
        for k, m in enumerate(modes):
            rows = [r for r in doc["rows"] if r["mode"] == m]
            x = np.array([pos[r["sweep"][sweep["variable"]]] for r in rows]) + (k - (len(modes) - 1) / 2) * width
            rate = np.array([r["success_rate"] for r in rows])
            lo, hi = np.array([r["ci"] for r in rows]).T
            axes[0].errorbar(x, 100 * rate, yerr=[100 * (rate - lo), 100 * (hi - rate)], fmt="o-", capsize=4,
                             color=colours[m], label=m)
            tm = [np.nan if r["time_to_goal"]["mean"] is None else r["time_to_goal"]["mean"] for r in rows]
            axes[1].plot(x, tm, "o-", color=colours[m], label=m)
        for ax in axes:
            ax.set_xticks(range(len(values)), [f"{v:g}" for v in values])
            label = "position uncertainty factor (× U)" if sweep["variable"] == "position" else "friction coefficient"
            ax.set_xlabel(label)
        axes[0].legend(fontsize=8, loc="lower left")
    axes[0].set_ylabel("success (%), 95% Wilson interval")
    axes[0].set_ylim(0, 105)
    axes[1].set_ylabel("time to goal (s): mean" + (", p95 tick" if sweep is None else ""))
    fig.suptitle(f"{doc['task']}: {doc['trials']} paired trials per mode, seed {doc['seed']}")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
