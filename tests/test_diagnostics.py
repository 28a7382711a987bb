"""Tasks a new user writes (branch user12): why a task has no plan, and the task-file mistakes
`pfplan check` must name. The files are under tests/data/user12/: an 8 mm peg into a hole
chamfered on one side (asym_chamfer_2d.yaml, which plans) and variants of it, each with one
mistake a user made."""

from __future__ import annotations

import pytest

from conftest import ROOT
from pfplan.cli import main

DATA = ROOT / "tests" / "data" / "user12"


def _run(capsys, *argv) -> tuple[int, str]:
    code = main(list(argv))
    err = capsys.readouterr().err.strip().splitlines()
    return code, err[-1] if err else ""


def test_the_base_task_plans(capsys):
    assert _run(capsys, "plan", str(DATA / "asym_chamfer_2d.yaml"), "-q")[0] == 0


@pytest.mark.parametrize("name, said", [
    # two walls of a hole wider than the peg are never touched together
    ("goal_two_walls", "no contact formation inside the workspace touches 'left' and 'right' together"),
    # a part outside the workspace is never touched
    ("goal_out_of_reach", "'shelf' is never touched inside the workspace"),
])
def test_an_unreachable_goal_is_reported_as_unreachable_with_the_reason(capsys, name, said):
    code, line = _run(capsys, "plan", str(DATA / f"{name}.yaml"), "-q", "--no-cache")
    assert code == 3, line
    assert "the goal cannot be reached" in line and said in line, line
    assert "is the goal reachable" not in line, line  # the question is answered, not asked
    assert "--resolution" not in line, line  # no finer grid makes it reachable


def test_an_uncertainty_wider_than_the_workspace_is_named_and_no_resolution_is_promised(capsys):
    code, line = _run(capsys, "plan", str(DATA / "uncertainty_wider_than_workspace.yaml"), "-q", "--no-cache")
    assert code == 3, line
    assert "the position uncertainty spans half the workspace or more along x" in line, line
    assert "narrow uncertainty.position" in line, line
    assert "plan with --resolution" not in line, line  # at the suggested 0.125 it still had no goal state


def test_a_goal_region_outside_the_workspace_is_bad_input(capsys):
    code, line = _run(capsys, "check", str(DATA / "region_outside_workspace.yaml"))
    assert code == 2
    assert "goal.region.y" in line and "[-0.05, -0.04]" in line and "workspace.y [-0.01, 0.006]" in line, line


def test_a_part_written_in_millimetres_is_named_with_the_unit(capsys):
    path = str(DATA / "peg_in_millimetres.yaml")
    code, line = _run(capsys, "check", path)
    assert code == 2
    assert "'peg' spans more than 1 m" in line and "in metres" in line, line
    assert line.startswith(f"pfplan check: error: {path}: start.configuration:"), line  # the file, as every task error


def test_a_start_outside_the_workspace_shows_tidy_numbers(tmp_path, capsys):
    text = (DATA / "asym_chamfer_2d.yaml").read_text().replace("configuration: [-0.005, 0.003]",
                                                                "configuration: [-0.005, 0.009]")
    p = tmp_path / "t.yaml"
    p.write_text(text)
    code, line = _run(capsys, "check", str(p))
    assert code == 2
    assert "got [0.0085, 0.0095]" in line, line  # not 0.008499999999999999


def test_a_goal_within_u_plus_a_grid_cell_of_the_workspace_is_warned_about(tmp_path, capsys):
    """The paper's block corner (U = 3 mm, cells of 0.75 mm) with the workspace 3.3 mm past the
    walls: farther than U, nearer than U plus a cell. It has no plan (every operator from OO may
    leave the workspace) and, before, no warning said why; at the bound the warning suggests it
    plans. The 3-dof case of the same kind (odd_corner_3d in BENCHMARKS.md, branch user12) planned
    away from the corner and looped in every damping trial; at the suggested bound, 5 of 5."""
    import yaml

    d = yaml.safe_load((ROOT / "tasks" / "block_corner_2d.yaml").read_text())
    d["workspace"] = {"x": [-0.0033, 0.15], "y": [-0.0033, 0.15]}
    p = tmp_path / "corner.yaml"
    p.write_text(yaml.safe_dump(d))
    assert main(["plan", str(p)]) == 3
    err = capsys.readouterr().err
    assert "warning: goal surface" in err and "plus a grid cell" in err, err
    assert "move workspace.x low to -0.00525 or beyond" in err, err  # 1.5 U + a cell past the wall
    d["workspace"] = {"x": [-0.00525, 0.15], "y": [-0.00525, 0.15]}
    p.write_text(yaml.safe_dump(d))
    assert main(["plan", str(p)]) == 0
    assert "warning" not in capsys.readouterr().err


@pytest.mark.parametrize("verb", ["simulate", "compare"])
def test_simulate_and_compare_give_the_same_reason_as_plan(capsys, verb):
    code, line = _run(capsys, verb, str(DATA / "goal_two_walls.yaml"), "--trials", "1", "-q")
    assert code == 3, line
    assert line.startswith(f"pfplan {verb}: error:") and "the goal cannot be reached" in line, line
