"""The plan verb: summary, plan file, figure, and refusing to overwrite what is not ours."""

from __future__ import annotations

import json

from conftest import ROOT
from pfplan.cli import main

CORNER = str(ROOT / "tasks" / "block_corner_2d.yaml")


def test_plan_writes_a_plan_file_and_a_figure(tmp_path, capsys):
    out, fig = tmp_path / "plan.json", tmp_path / "graphs.png"
    assert main(["plan", CORNER, "--from", "aO", "-o", str(out), "--figure", str(fig)]) == 0
    text = capsys.readouterr().out
    assert "CGraph: 9 states, 13 edges" in text and "common operator: 225.0°" in text
    doc = json.loads(out.read_text())
    assert doc["format"] == "pfplan.plan/1" and doc["initial"] == ["aO"]
    ops = doc["solution"]["operators"]
    assert set(ops) == {"aO", "aA", "abO", "abA", "abB"}
    for op in ops.values():
        assert set(op["specs"]) == {"damping", "stiffness", "hybrid"}
        assert abs(sum(x * x for x in op["central"]) - 1) < 1e-6
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plan_refuses_to_overwrite_a_file_that_is_not_a_plan(tmp_path, capsys):
    notes = tmp_path / "notes.json"
    notes.write_text('{"mine": true}')
    assert main(["plan", CORNER, "-o", str(notes)]) != 0
    assert json.loads(notes.read_text()) == {"mine": True}
    assert "refusing to overwrite" in capsys.readouterr().err


def test_plan_from_an_unknown_state_is_an_error(capsys):
    assert main(["plan", CORNER, "--from", "zzZ"]) == 2
    err = capsys.readouterr().err
    assert "unknown PF-state 'zzZ'" in err and len(err.strip().splitlines()) == 1


def test_bad_arguments_are_one_line(capsys):
    import pytest

    for argv in (["simulate", CORNER, "--mode", "magic"], ["plan"], ["frobnicate"], ["plan", CORNER, "--seed", "x"]):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and "error:" in err, err


def test_an_impossible_task_is_reported_as_such(tmp_path, capsys):
    """Floor and wall far apart: no state touches both, so no plan exists (exit 3, one line)."""
    import yaml

    d = yaml.safe_load(open(CORNER))
    d["environment"][1]["position"] = [-0.125, 0.12, 0.0]  # the wall 10 cm left of the floor's end
    d["workspace"] = {"x": [-0.01, 0.15], "y": [-0.01, 0.15]}
    p = tmp_path / "apart.yaml"
    p.write_text(yaml.safe_dump(d))
    assert main(["plan", str(p)]) == 3
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert "no PF-state is a goal" in lines[-1] and all(x.startswith("warning:") for x in lines[:-1]), err
    assert any("'wall' has no C-surface" in x for x in lines[:-1]), err  # the part out of reach is named


def test_tasks_the_planner_cannot_handle_yet_are_refused_with_the_reason(tmp_path, capsys):
    import yaml

    cases = []
    d = yaml.safe_load(open(CORNER))
    d["dofs"] = ["x", "y", "z", "rz"]
    d["start"] = {"configuration": [0.10, 0.03, 0.0, 0.0], "spread": [0.005, 0.005, 0.0, 0.0]}
    d["uncertainty"]["position"] = [0.003, 0.003, 0.003, 0.02]
    d["workspace"].update(z=[-0.01, 0.01], rz=[-0.2, 0.2])
    cases.append((d, "4 dofs"))
    d = yaml.safe_load(open(CORNER))
    d["planning"] = {"resolution": 0.01}
    cases.append((d, "cells"))
    for k, (task, needle) in enumerate(cases):
        p = tmp_path / f"t{k}.yaml"
        p.write_text(yaml.safe_dump(task))
        assert main(["check", str(p)]) == 0  # a valid task file
        capsys.readouterr()
        assert main(["plan", str(p)]) == 4
        err = capsys.readouterr().err
        assert needle in err and len(err.strip().splitlines()) == 1, err
