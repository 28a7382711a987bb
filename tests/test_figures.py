"""Figures (issue 12, item 10): layered graphs without overlapping nodes, SP maps in mm with a legend."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from conftest import ROOT, analysis, task_params
from pfplan.figures import draw_comparison, draw_graphs, layered_layout, node_size
from pfplan.pipeline import solve


@pytest.mark.parametrize("task", task_params())
def test_graph_layouts_are_layered_and_no_two_nodes_overlap(task):
    an = analysis(str(ROOT / "tasks" / task))
    sol = solve(an)
    goals = {s.name for s in an.partition.states if s.goal}
    for g in (an.cgraph, sol.graph()):
        pos = layered_layout(g, sol.initial, goals)
        assert set(pos) == set(g.nodes)
        ys = {n: y for n, (x, y) in pos.items()}
        top, bottom = max(ys.values()), min(ys.values())
        assert all(ys[s] == top for s in sol.initial if s in g)
        assert all(ys[s] == bottom for s in goals if s in g and s not in sol.initial)
        assert all(ys[n] > bottom for n in g.nodes if n not in goals)
        for a, b in itertools.combinations(pos, 2):  # one unit apart at least: circles of < 1 unit never touch
            assert np.hypot(pos[a][0] - pos[b][0], pos[a][1] - pos[b][1]) >= 1.0 - 1e-9, (a, b)


def test_symmetric_states_of_the_corner_get_their_own_places():
    an = analysis(str(ROOT / "tasks" / "block_corner_2d.yaml"))
    sol = solve(an, "aO")
    pos = layered_layout(sol.graph(), sol.initial, {"abAB"})
    assert pos["abA"] != pos["abB"] and pos["abA"][1] == pos["abB"][1]


def test_the_figure_is_a_png_of_the_expected_size(tmp_path):
    an = analysis(str(ROOT / "tasks" / "peg_hole_2d.yaml"))
    out = tmp_path / "f.png"
    draw_graphs(an, solve(an), out)
    from matplotlib.image import imread

    img = imread(out)
    assert out.read_bytes()[:4] == b"\x89PNG" and img.shape[1] > 2 * img.shape[0]
    assert node_size(an.cgraph) >= 26.0 ** 2


def test_the_comparison_chart_and_table_show_a_mode_that_never_reached_the_goal(tmp_path):
    from matplotlib.image import imread

    from pfplan.report import comparison_table, results_table
    from pfplan.spec import load_task
    from pfplan.stats import pairs, row
    from pfplan.trials import summarise

    task = load_task(ROOT / "tasks" / "block_corner_2d.yaml")
    rec = {"trial": 0, "success": True, "reason": None, "time": 1.5, "peak_force": 4.0, "replans": 0,
           "sim_time": 2.0, "wall_time": 1.0}
    results = [summarise(task, "damping", 0, [rec]),
               summarise(task, "position", 0, [dict(rec, success=False, reason="goal not touched")])]
    doc = {"task": task.name, "seed": 0, "trials": 1, "sweep": None, "rows": [row(s) for s in results],
           "pairs": pairs(results)}
    out = tmp_path / "c.png"
    draw_comparison(doc, out)
    assert out.read_bytes()[:4] == b"\x89PNG" and imread(out).shape[1] > 2 * imread(out).shape[0]
    lines = results_table(results).splitlines()
    assert len(lines) == 4 and lines[2].split()[:3] == ["damping", "1/1", "100%"]
    assert "goal not touched:1" in lines[3] and lines[3].split()[3] == "-"  # no time to goal
    text = comparison_table(doc).splitlines()
    assert text[3].split()[:5] == ["damping", "1/1", "100%", "[21%,", "100%]"]
    assert text[4].split()[:5] == ["position", "0/1", "0%", "[0%,", "79%]"] and "goal not touched:1" in text[4]
    assert text[-1].split() == ["damping", "vs", "position", "1", "0", "1"]


def test_the_sweep_chart_is_drawn_against_the_sweep_variable(tmp_path):
    from pfplan.spec import load_task
    from pfplan.stats import row
    from pfplan.trials import summarise

    task = load_task(ROOT / "tasks" / "block_corner_2d.yaml")
    rec = {"trial": 0, "success": True, "reason": None, "time": 1.5, "peak_force": 4.0, "replans": 0,
           "sim_time": 2.0, "wall_time": 1.0}
    rows = [row(summarise(task, m, 0, [dict(rec, success=k > 0)]), {"position": k})
            for k in (0.5, 1.0, 2.0) for m in ("damping", "spiral")]
    doc = {"task": task.name, "seed": 0, "trials": 1, "sweep": {"variable": "position", "values": [0.5, 1.0, 2.0]},
           "rows": rows, "pairs": []}
    out = tmp_path / "s.png"
    draw_comparison(doc, out)
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_a_graph_too_wide_for_its_panel_is_drawn_capped_with_unlabelled_nodes(tmp_path, monkeypatch):
    """A user's x y rz peg (1,042 states) made a PNG 56,529 pixels wide; the panels are now capped at
    MAX_PANEL_INCHES. Here the cap is lowered so that the 33 states of peg_hole_2d exceed it."""
    import pfplan.figures as figures
    from matplotlib.image import imread

    an = analysis(str(ROOT / "tasks" / "peg_hole_2d.yaml"))
    sol = solve(an)
    wide = tmp_path / "wide.png"
    draw_graphs(an, sol, wide)
    monkeypatch.setattr(figures, "MAX_PANEL_INCHES", 3.0)
    narrow = tmp_path / "narrow.png"
    draw_graphs(an, sol, narrow)
    dpi = 110
    assert imread(narrow).shape[1] <= dpi * (7.0 + 1.2 + 2 * 3.0) + 2  # the map's 8.2 in plus two capped panels
    assert imread(narrow).shape[1] < imread(wide).shape[1]
