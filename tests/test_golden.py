"""Refactors keep plans and trials: the shipped tasks against tests/data/golden.

Regenerate with tests/data/regenerate_golden.py only when a change is meant to alter them.

On a machine whose floating-point fingerprint (``regenerate_golden.fingerprint``: numpy's SIMD
kernels and OpenBLAS's products on fixed inputs) equals the one recorded with the files
(``machine.json``), plans and trials are compared byte for byte. On another CPU numpy and OpenBLAS
pick other kernels and the last bits differ (measured: directions one ulp apart in a plan; in a
trial, the same successes and end states, times 10 ms and peak forces up to 12 % apart, one
transient state more or less), so there the comparison is exact in what is discrete (a plan's
states, names and graphs; a trial's success, failure reason, end state and contacts) and close in
the numbers (:data:`PLAN_REL`, :data:`TIME_TOL`, :data:`FORCE_TOL`). Determinism on one machine is
tested on every machine (plan and simulate twice).
"""
from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import pytest

from pfplan import cli

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("regenerate_golden", ROOT / "tests/data/regenerate_golden.py")
golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden)

#: a plan's numbers on another machine: relative and absolute tolerance
PLAN_REL, PLAN_ABS = 1e-9, 1e-12
#: a trial's times (s) on another machine
TIME_TOL = 0.1
#: a trial's peak forces on another machine (relative)
FORCE_TOL = 0.25
#: the numbers of a trial document under these keys, on another machine: (relative, absolute) tolerance
TRIAL_TOLERANCES = {"time_to_goal": (0.0, TIME_TOL), "time": (0.0, TIME_TOL), "sim_time": (0.0, TIME_TOL),
                    "peak_force": (FORCE_TOL, 0.0)}
#: what a trial's record keeps on another machine besides its numbers' tolerances
RUN_KEYS = ("trial", "success", "reason", "contacts")


def same_machine() -> bool:
    """The golden files were written by a machine that computes as this one does."""
    return (golden.MACHINE.exists()
            and json.loads(golden.MACHINE.read_text()).get("fingerprint") == golden.fingerprint())


def _run(*args: str) -> None:
    assert cli.main([*args, "--quiet", "--no-cache"]) == 0


def first_difference(ours, theirs, path: str = "", rel: float = PLAN_REL, abs_: float = PLAN_ABS,
                     tolerances: dict | None = None) -> str | None:
    """Where two JSON documents differ beyond the tolerances (a path and both values), or None.

    ``tolerances`` maps a key to ``(rel, abs)`` for the numbers under it (nested keys inherit)."""
    tolerances = tolerances or {}
    if isinstance(ours, dict) and isinstance(theirs, dict):
        if ours.keys() != theirs.keys():
            return f"{path}: keys {sorted(ours.keys() ^ theirs.keys())} in one only"
        for k in ours:
            r, a = tolerances.get(k, (rel, abs_))
            found = first_difference(ours[k], theirs[k], f"{path}.{k}", r, a, tolerances)
            if found:
                return found
        return None
    if isinstance(ours, list) and isinstance(theirs, list):
        if len(ours) != len(theirs):
            return f"{path}: {len(ours)} items against {len(theirs)}"
        for i, (x, y) in enumerate(zip(ours, theirs)):
            found = first_difference(x, y, f"{path}[{i}]", rel, abs_, tolerances)
            if found:
                return found
        return None
    if isinstance(ours, bool) or isinstance(theirs, bool):
        return None if type(ours) is type(theirs) and ours == theirs else f"{path}: {ours!r} against {theirs!r}"
    if isinstance(ours, (int, float)) and isinstance(theirs, (int, float)):
        return None if math.isclose(ours, theirs, rel_tol=rel, abs_tol=abs_) else f"{path}: {ours!r} against {theirs!r}"
    return None if ours == theirs else f"{path}: {ours!r} against {theirs!r}"


def test_first_difference_tells_ulps_from_changes():
    a = {"x": [0.49255495294387347, 1], "name": "abO", "t": {"time": 1.66}}
    assert first_difference({"x": [0.4925549529438734, 1], "name": "abO", "t": {"time": 1.66}}, a) is None
    assert first_difference({"x": [0.492555, 1], "name": "abO", "t": {"time": 1.66}}, a) == \
        ".x[0]: 0.492555 against 0.49255495294387347"
    assert first_difference({"x": [0.49255495294387347, 1], "name": "abA", "t": {"time": 1.66}}, a).startswith(".name")
    assert first_difference({"x": [0.49255495294387347, 1], "name": "abO", "t": {"time": 1.67}}, a) is not None
    assert first_difference({"x": [0.49255495294387347, 1], "name": "abO", "t": {"time": 1.67}}, a,
                            tolerances={"time": (0.0, 0.05)}) is None
    assert first_difference({"x": [0.49255495294387347, 1, 2], "name": "abO", "t": {"time": 1.66}}, a) is not None
    assert first_difference({"x": [True, 1], "name": "abO", "t": {"time": 1.66}},
                            {"x": [1.0, 1], "name": "abO", "t": {"time": 1.66}}) is not None


@pytest.mark.parametrize("task", golden.PLAN_TASKS)
def test_plan_file_matches_golden(task, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    out = tmp_path / "plan.json"
    _run("plan", f"tasks/{task}.yaml", "-o", str(out))
    expected = golden.GOLDEN / f"{task}.plan.json"
    if same_machine():
        assert out.read_bytes() == expected.read_bytes()
    else:
        assert first_difference(json.loads(out.read_text()), json.loads(expected.read_text())) is None


def test_the_same_task_gives_the_same_plan_bytes(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    for name in ("a.json", "b.json"):
        _run("plan", "tasks/peg_hole_2d.yaml", "-o", str(tmp_path / name))
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()


def _simulate(task: str, mode: str, out: Path) -> dict:
    _run("simulate", f"tasks/{task}.yaml", "--plan", str(golden.GOLDEN / f"{task}.plan.json"),
         "--mode", mode, "--trials", str(golden.TRIALS), "--seed", str(golden.SEED), "--json", str(out))
    return golden.without_wall_clock(json.loads(out.read_text()))


def loosely(document: dict) -> dict:
    """A results document as compared on another machine: the summary, and per trial
    :data:`RUN_KEYS`, its end state and its numbers (times, forces, draws)."""
    runs = [{**{k: r[k] for k in RUN_KEYS}, "end": r["states"][-1] if r["states"] else None,
             "time": r["time"], "sim_time": r["sim_time"], "peak_force": r["peak_force"],
             "offset": r["offset"], "start": r["start"]} for r in document["runs"]]
    return {**{k: v for k, v in document.items() if k not in ("runs", "replans")}, "runs": runs}


@pytest.mark.parametrize("task", golden.TRIAL_TASKS)
@pytest.mark.parametrize("mode", golden.MODES)
def test_trials_of_a_seed_match_golden(task, mode, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    ours = _simulate(task, mode, tmp_path / "results.json")
    expected = json.loads((golden.GOLDEN / f"{task}.{mode}.results.json").read_text())
    if same_machine():
        assert ours == expected
    else:
        assert first_difference(loosely(ours), loosely(expected), tolerances=TRIAL_TOLERANCES) is None


def test_the_same_seed_gives_the_same_trials(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    assert _simulate("peg_hole_2d", "damping", tmp_path / "a.json") == \
        _simulate("peg_hole_2d", "damping", tmp_path / "b.json")


def test_the_loose_comparison_still_sees_a_changed_outcome():
    expected = json.loads((golden.GOLDEN / "peg_hole_2d.damping.results.json").read_text())
    assert first_difference(loosely(expected), loosely(expected), tolerances=TRIAL_TOLERANCES) is None
    for key, value in (("success", False), ("reason", "jammed"), ("states", ["OO"]), ("time", 9.0)):
        changed = json.loads(json.dumps(expected))
        changed["runs"][0][key] = value
        assert first_difference(loosely(changed), loosely(expected), tolerances=TRIAL_TOLERANCES) is not None, key
