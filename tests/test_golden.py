"""Refactors keep plans and trials byte for byte: the shipped tasks against tests/data/golden.

Regenerate with tests/data/regenerate_golden.py only when a change is meant to alter them.
"""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from pfplan import cli

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("regenerate_golden", ROOT / "tests/data/regenerate_golden.py")
golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden)


def _run(*args: str) -> None:
    assert cli.main([*args, "--quiet", "--no-cache"]) == 0


@pytest.mark.parametrize("task", golden.PLAN_TASKS)
def test_plan_file_is_byte_identical_to_golden(task, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    out = tmp_path / "plan.json"
    _run("plan", f"tasks/{task}.yaml", "-o", str(out))
    assert out.read_bytes() == (golden.GOLDEN / f"{task}.plan.json").read_bytes()


@pytest.mark.parametrize("task", golden.TRIAL_TASKS)
@pytest.mark.parametrize("mode", golden.MODES)
def test_trials_of_a_seed_match_golden(task, mode, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    out = tmp_path / "results.json"
    _run("simulate", f"tasks/{task}.yaml", "--plan", str(golden.GOLDEN / f"{task}.plan.json"),
         "--mode", mode, "--trials", str(golden.TRIALS), "--seed", str(golden.SEED), "--json", str(out))
    ours = golden.without_wall_clock(json.loads(out.read_text()))
    expected = json.loads((golden.GOLDEN / f"{task}.{mode}.results.json").read_text())
    assert ours == expected
