"""pfplan simulate end to end in Drake: a short run per mode and task, and the replay file."""

from __future__ import annotations

import json
import re

import pytest

from conftest import ROOT
from pfplan.cli import main

pytest.importorskip("pydrake")


RUNS = [(t, m) for t in ("block_corner_2d.yaml", "peg_hole_2d.yaml") for m in ("damping", "stiffness", "hybrid")]
RUNS.append(("block_corner_3d.yaml", "damping"))


@pytest.mark.parametrize("task,mode", RUNS)
def test_a_short_run_reaches_the_goal(tmp_path, capsys, task, mode):
    out = tmp_path / "results.json"
    code = main(["simulate", str(ROOT / "tasks" / task), "--mode", mode, "--trials", "1", "--seed", "3",
                 "--json", str(out)])
    assert code == 0
    res = json.loads(out.read_text())
    for key in ("task", "mode", "trials", "successes", "failures", "time_to_goal", "peak_force", "replans",
                "realtime_factor", "seed"):
        assert key in res
    assert res["mode"] == mode and res["trials"] == 1 and res["seed"] == 3
    run = res["runs"][0]
    assert res["successes"] == 1, run
    from pfplan.spec import load_task

    assert set(run["contacts"]) >= set(load_task(ROOT / "tasks" / task).goal.contacts)
    assert res["realtime_factor"] > 0 and res["peak_force"]["max"] > 0
    assert mode in capsys.readouterr().out


def test_the_replay_holds_the_scene_the_motion_the_state_and_the_arrow(tmp_path):
    plan, html = tmp_path / "plan.json", tmp_path / "run.html"
    task = str(ROOT / "tasks" / "block_corner_2d.yaml")
    assert main(["plan", task, "-o", str(plan)]) == 0
    assert main(["simulate", task, "--plan", str(plan), "--record", str(html)]) == 0
    text = html.read_text()
    assert "<html" in text[:500].lower() and not re.search(r'<script[^>]+src="http', text)
    import base64

    blobs = [base64.b64decode(m.group(1)) for m in re.finditer(r'data:[^;"]*;base64,([A-Za-z0-9+/=]+)', text)]
    everything = b"".join(blobs)
    assert b"set_animation" in everything
    for needle in (b"floor", b"wall", b"block", b"/pfplan/state/abAB", b"/pfplan/state/OO", b"arrow"):
        assert needle in everything, needle


def test_simulate_refuses_a_plan_of_another_task(tmp_path, capsys):
    plan = tmp_path / "plan.json"
    assert main(["plan", str(ROOT / "tasks" / "peg_hole_2d.yaml"), "-o", str(plan)]) == 0
    code = main(["simulate", str(ROOT / "tasks" / "block_corner_2d.yaml"), "--plan", str(plan)])
    assert code == 2
    err = capsys.readouterr().err
    assert "is a plan for task 'peg-hole-2d', not 'block-corner-2d'" in err and len(err.strip().splitlines()) == 1


def test_compare_runs_a_mode_and_the_baselines_on_the_same_draws(tmp_path, capsys):
    out, fig = tmp_path / "cmp.json", tmp_path / "cmp.png"
    code = main(["compare", str(ROOT / "tasks" / "peg_hole_2d.yaml"), "--modes", "damping,position", "--trials", "2",
                 "--json", str(out), "--figure", str(fig), "--jobs", "1"])
    assert code == 0
    res = json.loads(out.read_text())
    assert [r["mode"] for r in res["rows"]] == ["damping", "position"]
    assert res["rows"][0]["successes"] == 2
    assert all(r["trials"] == 2 for r in res["rows"])
    assert [(p["a"], p["b"]) for p in res["pairs"]] == [("damping", "position")]
    assert fig.read_bytes()[:4] == b"\x89PNG"
    assert "position" in capsys.readouterr().out


def test_compare_refuses_an_unknown_mode(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["compare", str(ROOT / "tasks" / "peg_hole_2d.yaml"), "--modes", "damping,magic"])
    assert exc.value.code == 2
    assert "--modes" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("task", ["block_corner_2d.yaml", "peg_hole_2d.yaml", "block_corner_3d.yaml"])
def test_forty_trials_per_mode_reach_the_goal_at_least_95_percent(task):
    """The acceptance figure at a smaller sample (bench/sim_trials.py runs 100)."""
    from models.runner import operators_for, run_trials
    from pfplan.pipeline import analyse
    from pfplan.spec import load_task

    an = analyse(load_task(ROOT / "tasks" / task))
    ops = operators_for(an, None)
    for mode in ("damping", "stiffness", "hybrid"):
        res = run_trials(an, ops, mode, 40, seed=11, progress=False)
        assert res["success_rate"] >= 0.95, (mode, res["failures"])
