"""pfplan compare: paired draws across modes, sweeps, the spiral section of a task, bad flags."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from conftest import ROOT
from pfplan.cli import main
from pfplan.errors import TaskError
from pfplan.spec import load_task, parse_yaml, task_from_dict
from pfplan.trials import BASELINES, draw_trial

PEG = ROOT / "tasks" / "peg_hole_2d.yaml"
ALL = ["damping", "stiffness", "hybrid", *BASELINES]


@pytest.fixture
def seen(monkeypatch):
    """Trials that record the draw each mode was given instead of simulating."""
    pytest.importorskip("pydrake")
    import models.baselines
    import models.runner

    got = []

    def fake(kind):
        def run(an, *rest):
            mode, draw = (rest[1], rest[2]) if kind == "planner" else (rest[0], rest[1])
            got.append((mode, draw))
            rec = {"trial": draw.index, "success": draw.offset[0] > 0, "reason": "jam", "time": 1.0,
                   "peak_force": 1.0, "replans": 0, "sim_time": 1.0, "wall_time": 1.0}
            return (rec, None) if kind == "planner" else rec
        return run

    monkeypatch.setattr(models.runner, "run_one", fake("planner"))
    monkeypatch.setattr(models.baselines, "run_baseline_trial", fake("baseline"))
    return got


def _same_draw(a, b) -> bool:
    return (a.index == b.index and np.array_equal(a.offset, b.offset) and np.array_equal(a.q0, b.q0)
            and np.array_equal(a.ft_bias, b.ft_bias) and a.push_time == b.push_time
            and np.array_equal(a.push_direction_W, b.push_direction_W))


def test_trial_k_of_every_mode_gets_the_same_draw(seen):
    from models.comparison import run_comparison

    task = load_task(PEG)
    an = SimpleNamespace(task=task)
    doc = run_comparison(task, lambda a: "ops", ALL, 4, seed=9, push=5.0, an=an, jobs=1)
    assert len(seen) == 5 * 4
    for k in range(4):
        draws = [d for m, d in seen if d.index == k]
        assert sorted(m for m, d in seen if d.index == k) == sorted(ALL)
        assert all(_same_draw(draws[0], d) for d in draws)
        assert _same_draw(draws[0], draw_trial(task, 9, k, 5.0))
    assert not np.array_equal(seen[0][1].offset, seen[1][1].offset)  # the trials differ from each other
    # the outcomes follow the draw, so every pair of modes agrees trial by trial
    assert all(p["only_a"] == p["only_b"] == 0 and p["p_value"] == 1.0 for p in doc["pairs"])
    assert len(doc["pairs"]) == 10 and [r["mode"] for r in doc["rows"]] == ALL


def test_a_sweep_plans_afresh_at_each_point_and_scales_the_draws(seen):
    from models.comparison import run_comparison

    task = load_task(PEG)
    analysed = []

    def analyse(t):
        analysed.append(t)
        return SimpleNamespace(task=t)

    doc = run_comparison(task, lambda a: "ops", ["damping", "spiral"], 3, seed=2, sweep=("position", [0.5, 2.0]),
                         analyse=analyse, jobs=1)
    assert [t.uncertainty.position for t in analysed] == [(0.0005, 0.0005), (0.002, 0.002)]
    # the grid cell stays the same in metres (a fraction of U, at most 1)
    assert [t.planning.resolution for t in analysed] == [min(1.0, task.planning.resolution / 0.5),
                                                         task.planning.resolution / 2.0]
    assert all(t.source is None for t in analysed)  # never the cache entry of the file as written
    assert [(r["mode"], r["sweep"]) for r in doc["rows"]] == [
        ("damping", {"position": 0.5}), ("spiral", {"position": 0.5}),
        ("damping", {"position": 2.0}), ("spiral", {"position": 2.0})]
    base = [draw_trial(task, 2, k).offset for k in range(3)]
    for m, d in seen:
        factor = d.offset / base[d.index]
        assert factor == pytest.approx(np.full(2, 0.5)) or factor == pytest.approx(np.full(2, 2.0))
    assert doc["sweep"] == {"variable": "position", "values": [0.5, 2.0]}


def test_a_sweep_point_without_a_plan_fails_the_planner_modes_only(seen):
    from models.comparison import run_comparison
    from pfplan.errors import NoPlanError

    task = load_task(PEG)

    def operators(an):
        if an.task.friction > 0.1:
            raise NoPlanError("state bO: no operator")
        return "ops"

    doc = run_comparison(task, operators, ["hybrid", "position"], 2, seed=0, sweep=("friction", [0.0, 0.3]),
                         analyse=lambda t: SimpleNamespace(task=t), jobs=1)
    rows = {(r["mode"], r["sweep"]["friction"]): r for r in doc["rows"]}
    assert rows[("hybrid", 0.3)]["failures"] == {"no plan": 2} and rows[("hybrid", 0.3)]["successes"] == 0
    assert "no plan" not in rows[("position", 0.3)]["failures"]
    assert doc["no_plan"] == [{"sweep": {"friction": 0.3}, "reason": "state bO: no operator"}]
    assert {m for m, d in seen} == {"hybrid", "position"} and len(seen) == 2 + 2 + 2


@pytest.mark.parametrize("argv,needle", [
    (["--sweep", "position"], "--sweep"), (["--sweep", "position=1,x"], "position=1,x"),
    (["--sweep", "speed=1,2"], "position=V1,V2"), (["--sweep", "friction=-0.1"], "friction coefficients >= 0"),
    (["--sweep", "position=1,1"], "distinct"), (["--modes", "damping,spiral,spiral"], "each once"),
    (["--jobs", "0"], "--jobs"), (["--modes", "position,magic"], "position, spiral")])
def test_bad_compare_flags_are_one_line_errors(capsys, argv, needle):
    with pytest.raises(SystemExit) as exc:
        main(["compare", str(PEG), *argv])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1


def test_a_sweep_with_a_plan_file_is_refused_before_any_work(tmp_path, capsys):
    pytest.importorskip("pydrake")
    plan = tmp_path / "p.json"
    plan.write_text("{}")
    assert main(["compare", str(PEG), "--plan", str(plan), "--sweep", "position=1,2"]) == 2
    err = capsys.readouterr().err
    assert "--sweep" in err and "--plan" in err and len(err.strip().splitlines()) == 1


SPIRAL_TASK = PEG.read_text()


def loads_task(text: str):
    return task_from_dict(parse_yaml(text))


@pytest.mark.parametrize("section,needle", [
    ("{pitch: -1}", "control.spiral.pitch: expected a positive number, got -1"),
    ("{speed: fast}", "control.spiral.speed: expected a positive number, got 'fast'"),
    ("{turns: 3}", "control.spiral.turns: unknown key; allowed keys here: direction,"),
    ("{direction: [0, -1, 0]}", "control.spiral.direction: expected a non-zero list of 2 numbers"),
    ("{direction: [0, 0]}", "control.spiral.direction: expected a non-zero list of 2 numbers"),
    ("[1, 2]", "control.spiral: expected a mapping")])
def test_bad_spiral_sections_are_one_line_errors(section, needle):
    with pytest.raises(TaskError) as exc:
        loads_task(SPIRAL_TASK + f"control: {{spiral: {section}}}\n")
    assert needle in str(exc.value) and "\n" not in str(exc.value)


def test_a_spiral_section_sets_its_keys_and_keeps_the_defaults():
    task = loads_task(SPIRAL_TASK + "control: {speed: 0.02, spiral: {pitch: 0.0003, direction: [0, -2]}}\n")
    s = task.control.spiral
    assert s.pitch == 0.0003 and s.direction == (0.0, -2.0) and task.control.speed == 0.02
    assert s.contact_force == load_task(PEG).control.spiral.contact_force
