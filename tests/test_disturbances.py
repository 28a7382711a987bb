"""Issue 12, items 7-8: faults are failed trials with their reason; pushes are seeded and applied in Drake."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

from conftest import ROOT, analysis
from pfplan.spec import load_task
from pfplan.trials import PUSH_WINDOW, draw_trial

PEG = ROOT / "tasks" / "peg_hole_2d.yaml"
CORNER3 = ROOT / "tasks" / "block_corner_3d.yaml"


def _old_draw_trial():
    """``draw_trial`` as it was before pushes were added (from git), or None outside a checkout."""
    try:
        src = subprocess.run(["git", "-C", str(ROOT), "show", "cc46f3c~1:pfplan/trials.py"], capture_output=True,
                             text=True, timeout=30, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    ns: dict = {}
    exec(compile(src, "old_trials.py", "exec"), ns)
    return ns["draw_trial"]


def test_the_push_draw_leaves_the_earlier_draws_unchanged():
    old = _old_draw_trial()
    if old is None:
        pytest.skip("no git history here")
    for path in (PEG, CORNER3):
        task = load_task(path)
        for seed, i in ((0, 0), (1, 7), (123, 42)):
            a, b = old(task, seed, i), draw_trial(task, seed, i, push=20.0)
            for f in ("q0", "offset", "offset_W", "ft_bias"):
                assert np.array_equal(getattr(a, f), getattr(b, f)), (path.name, seed, i, f)


def test_pushes_are_seeded_and_lie_in_the_tasks_translations():
    task = load_task(PEG)
    draws = [draw_trial(task, 5, i, push=20.0) for i in range(100)]
    again = [draw_trial(task, 5, i, push=20.0) for i in range(100)]
    assert all(a.push_time == b.push_time and np.array_equal(a.push_direction_W, b.push_direction_W)
               for a, b in zip(draws, again))
    assert draw_trial(task, 6, 0, push=20.0).push_time != draws[0].push_time
    t = np.array([d.push_time for d in draws])
    assert np.all((t >= PUSH_WINDOW[0]) & (t <= PUSH_WINDOW[1]))
    u = np.array([d.push_direction_W for d in draws])
    assert np.allclose(np.linalg.norm(u, axis=1), 1) and np.all(u[:, 2] == 0)  # x, y only
    assert u[:, 0].min() < -0.9 and u[:, 0].max() > 0.9 and u[:, 1].min() < -0.9 and u[:, 1].max() > 0.9
    assert draws[0].push_newtons == 20.0 and draw_trial(task, 5, 0).push_newtons == 0.0


pydrake = pytest.importorskip("pydrake")


def _policy_toward(direction):
    from controllers.command import Command

    def policy(t, q, f):
        return Command.damping(np.asarray(direction, float), 0.01, 0.006, state="test")

    return policy


def test_a_push_moves_the_part_in_the_drake_scene():
    """The same free-space motion with and without a sideways pulse: only the pushed run is displaced."""
    from models.scene import Push
    from models.trial import run_trial

    task = load_task(PEG)
    q0 = np.asarray(task.start.configuration)
    kw = dict(duration=0.6)
    calm = run_trial(task, _policy_toward([1.0, 0.0]), "damping", q0, **kw)
    push = Push(newtons=20.0, start=0.2, duration=0.05, direction_W=np.array([0.0, 1.0, 0.0]))
    pushed = run_trial(task, _policy_toward([1.0, 0.0]), "damping", q0, push=push, **kw)
    assert calm.fault is None and pushed.fault is None
    k = int(np.searchsorted(calm.t, 0.25))
    dy = pushed.q[k - 3:k + 2, 1] - calm.q[k - 3:k + 2, 1]
    assert np.max(dy) > 1e-4, dy  # pushed along +y
    assert np.max(np.abs(pushed.q[:8] - calm.q[:8])) < 1e-9  # identical before the pulse
    assert pushed.push_applied and not calm.push_applied
    assert np.max(np.abs(pushed.f_meas[k - 3:k + 2, 1])) > 5.0  # the F/T sensor reads the pulse
    assert np.max(np.abs(calm.f_meas[:, 1])) < 1.0


def test_faults_are_failed_trials_and_the_campaign_goes_on(monkeypatch):
    """A solver failure in one trial, a part thrown out of the workspace in another: both failed
    trials with their reasons, the other trials run and succeed."""
    import models.trial
    from models.campaign import run_campaign
    from models.runner import operators_for
    from pydrake.systems.analysis import Simulator

    an = analysis(str(PEG))
    ops = operators_for(an, None)
    calls = {"n": 0}

    class FailingInTrialOne(Simulator):
        def __init__(self, *a):
            super().__init__(*a)
            calls["n"] += 1
            self._fail = calls["n"] == 2

        def AdvanceTo(self, t):
            if self._fail and t > 0.3:
                raise RuntimeError("MultibodyPlant's discrete update solver failed to converge")
            return super().AdvanceTo(t)

    monkeypatch.setattr(models.trial, "Simulator", FailingInTrialOne)
    res = run_campaign(an, ops, "damping", 3, seed=1)
    runs = res["runs"]
    assert [r["success"] for r in runs] == [True, False, True]
    assert runs[1]["reason"] == "solver failure" and "failed to converge" in runs[1]["fault"]
    assert res["failures"] == {"solver failure": 1}
    monkeypatch.undo()
    thrown = run_campaign(an, ops, "damping", 2, seed=1, push=1e6)
    reasons = {r["reason"] for r in thrown["runs"] if r["push"]["applied"]}
    assert reasons == {"left the workspace"}, thrown["runs"]


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_a_non_finite_state_is_a_fault_not_a_crash():
    from models.scene import Push
    from models.trial import run_trial

    task = load_task(PEG)
    push = Push(newtons=np.inf, start=0.1, duration=0.05, direction_W=np.array([0.0, 1.0, 0.0]))
    log = run_trial(task, _policy_toward([0.0, -1.0]), "damping", np.asarray(task.start.configuration),
                    push=push, duration=0.5)
    assert log.fault is not None and log.fault.split(" at ")[0] in ("diverged", "solver failure",
                                                                   "left the workspace"), log.fault
    assert log.sim_time < 0.5


def test_simulate_push_reports_the_pushed_and_recovered_trials(tmp_path, capsys):
    from pfplan.cli import main

    out = tmp_path / "r.json"
    assert main(["simulate", str(PEG), "--push", "20", "--trials", "3", "--seed", "1", "--json", str(out),
                 "--quiet"]) == 0
    res = json.loads(out.read_text())
    assert res["format"] == "pfplan.results/1" and res["push"] == 20.0
    assert res["pushed"] == sum(r["push"]["applied"] for r in res["runs"])
    assert res["recovered"] == sum(r["success"] for r in res["runs"] if r["push"]["applied"])
    assert "push 20 N" in capsys.readouterr().out


def test_offsets_beyond_the_declared_uncertainty_are_the_same_draws_scaled():
    task = load_task(PEG)
    U = np.asarray(task.uncertainty.position)
    for i in range(20):
        a, b = draw_trial(task, 3, i), draw_trial(task, 3, i, offset_scale=1.5)
        assert np.array_equal(a.offset, draw_trial(task, 3, i, offset_scale=1.0).offset)
        assert np.allclose(b.offset, 1.5 * a.offset) and np.array_equal(a.q0, b.q0)
    big = np.array([draw_trial(task, 3, i, offset_scale=1.5).offset for i in range(200)])
    assert np.any(np.abs(big) > U) and np.all(np.abs(big) <= 1.5 * U)


def test_simulate_offset_scale_runs_and_is_recorded(tmp_path):
    from pfplan.cli import main

    out = tmp_path / "r.json"
    assert main(["simulate", str(PEG), "--offset-scale", "1.5", "--trials", "2", "--seed", "4", "--json", str(out),
                 "--quiet"]) == 0
    res = json.loads(out.read_text())
    U = np.asarray(load_task(PEG).uncertainty.position)
    assert res["offset_scale"] == 1.5
    want = [draw_trial(load_task(PEG), 4, i, offset_scale=1.5).offset for i in range(2)]
    assert all(np.allclose(r["offset"], w) for r, w in zip(res["runs"], want))
    assert np.max(np.abs(want) / U) <= 1.5
