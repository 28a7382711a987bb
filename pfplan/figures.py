"""Pictures of the partition and the graphs (matplotlib, imported only here)."""

from __future__ import annotations

from pathlib import Path

import networkx as nx
import numpy as np

from pfplan.pipeline import Analysis
from pfplan.planner import Solution


def _layout(g: nx.Graph) -> dict:
    """A deterministic layout that keeps the graph readable."""
    return nx.kamada_kawai_layout(g) if g.number_of_nodes() > 2 else nx.circular_layout(g)


def save_figure(fig, path: str | Path, dpi: int = 110) -> None:
    """Render a matplotlib figure as PNG and write it atomically (:func:`pfplan.outputs.atomic_write`)."""
    import io

    from pfplan.outputs import atomic_write

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    atomic_write(path, buf.getvalue())


def draw_graphs(an: Analysis, sol: Solution | None, path: str | Path) -> None:
    """Write a PNG: the SP map (2 dof), the CGraph and the SOLGraph."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    part = an.partition
    panels = 3 if sol is not None else 2
    fig, axes = plt.subplots(1, panels, figsize=(6 * panels, 5.5))
    ax = axes[0]
    if part.task.n == 2:
        grid = part.sp_grid.T.astype(float)
        grid[grid < 0] = np.nan
        ws = np.asarray(part.task.workspace)
        ax.imshow(grid, origin="lower", extent=[ws[0, 0], ws[0, 1], ws[1, 0], ws[1, 1]], cmap="tab20",
                  interpolation="nearest", aspect="auto")
        centres = part.centres()
        flat = part.sp_grid.ravel()
        for sp in part.sps:
            c = centres[flat == sp.index].mean(axis=0)
            ax.text(c[0], c[1], sp.name or "OO", ha="center", va="center", fontsize=8)
        for s in an.cs.surfaces:
            ax.plot(s.points[:, 0], s.points[:, 1], ".", ms=1, color="k")
        ax.set_xlabel(f"{part.task.dofs[0]} (measured)")
        ax.set_ylabel(f"{part.task.dofs[1]} (measured)")
        ax.set_title("SPs of measured configurations; C-surfaces in black")
    else:
        ax.axis("off")
        ax.text(0.5, 0.5, f"{part.task.n}-dof SP map: see `pfplan view`", ha="center")
    pos = _layout(an.cgraph)
    goal = {s.name for s in part.states if s.goal}
    colours = ["tab:green" if n in goal else ("tab:blue" if part.state(n).null_force else "tab:orange")
               for n in an.cgraph.nodes]
    nx.draw_networkx(an.cgraph, pos=pos, ax=axes[1], node_color=colours, node_size=500, font_size=7)
    axes[1].set_title(f"CGraph: {an.cgraph.number_of_nodes()} states, {an.cgraph.number_of_edges()} edges\n"
                      "blue null-force, orange force, green goal")
    if sol is not None:
        g = sol.graph()
        pos2 = _layout(g)
        colours = ["tab:green" if n in goal else ("tab:red" if n in sol.initial else "tab:gray") for n in g.nodes]
        nx.draw_networkx(g, pos=pos2, ax=axes[2], node_color=colours, node_size=500, font_size=7, arrows=True,
                         arrowsize=14, connectionstyle="arc3,rad=0.1")
        axes[2].set_title(f"SOLGraph: {len(sol.states)} states, {len(sol.transitions)} transitions\n"
                          "red initial, green goal")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
