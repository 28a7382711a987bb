"""Generated task families (pfplan/families.py) and the run-time loop escape, in Drake.

The full family (32 tasks, 20 trials per mode) is ``bench/families.py``; here a seeded
sample plans soundly or is refused with its reason, and runs a trial per mode; the whole
family at a few trials each is ``make test-all``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import ROOT, analysis
from pfplan.errors import PfplanError
from pfplan.run_operators import Operators
from pfplan.families import corner_task, family, slot_task
from pfplan.pipeline import analyse, solve
from pfplan.planner import plan
from pfplan.solution import soundness
from pfplan.spec import MODES, task_from_dict
from pfplan.trials import draw_trial



def _plan_or_refuse(doc):
    """The task's analysis and a sound plan, or ``None`` with a one-line reason."""
    try:
        an = analyse(task_from_dict(doc))
        sol = solve(an)
    except PfplanError as exc:
        msg = str(exc)
        assert msg and "\n" not in msg
        return None
    assert soundness(an.space, sol) == []
    return an, sol


def test_generated_tasks_are_valid_and_reproducible_from_their_seed():
    docs = family(5, 12, 4)
    assert docs == family(5, 12, 4)
    assert docs != family(6, 12, 4)
    for d in docs:
        task = task_from_dict(d)  # a valid task file
        u = np.asarray(task.uncertainty.position)
        assert task.n == 2 and np.all(u > 0)
    slots = [d for d in docs if d["name"].startswith("slot")]
    widths = [d["moving"]["size"][0] for d in slots]
    assert min(widths) >= 0.006 and max(widths) <= 0.016
    kinds = {(len(d["environment"][0]["vertices"]), len(d["environment"][1]["vertices"])) for d in slots}
    assert len(kinds) >= 2  # chamfered and plain edges both drawn


def test_a_slot_document_has_the_asked_clearance_and_chamfer():
    from pfplan.families import slot_document

    doc = slot_document(width=0.01, clearance=0.0004, depth=0.008, chamfer_left=30.0, chamfer_right=None,
                        chamfer_size=0.001, step=0.002, start_dx=-0.005, start_dy=0.003, u=0.001)
    left, right = (np.asarray(p["vertices"])[:, :2] for p in doc["environment"][:2])
    inner_left = left[:, 0].max()
    inner_right = right[:, 0].min()
    assert math.isclose(inner_right - inner_left, 0.0104, abs_tol=1e-9)  # the slot: width + clearance
    bevel = left[(left[:, 0] < inner_left - 1e-9) & (left[:, 1] > -0.008 + 1e-9)]
    top = bevel[:, 1].max()
    # the bevel runs 1 mm across and 1/tan(30 deg) mm down: 30 degrees from the vertical wall
    low = left[np.isclose(left[:, 0], inner_left)][:, 1].max()
    assert math.isclose(top - low, 0.001 / math.tan(math.radians(30)), rel_tol=1e-4)
    assert right[:, 1].max() == pytest.approx(0.002)  # the step raises the right rim


@pytest.mark.parametrize("doc", family(11, 3, 1), ids=lambda d: d["name"])
def test_a_seeded_sample_plans_soundly_and_reaches_the_goal_in_every_mode(doc):
    from models.runner import run_one

    out = _plan_or_refuse(doc)
    if out is None:
        return
    an, sol = out
    ops = Operators.from_solution(an, sol)
    for k, mode in enumerate(MODES):
        rec, _ = run_one(an, ops, mode, draw_trial(an.task, 1, k))
        assert rec["success"], (mode, rec["reason"], rec["states"][-8:])


@pytest.mark.slow
def test_the_whole_family_plans_soundly_and_reaches_the_goal():
    from models.runner import run_trials

    fails = []
    for doc in family(1, 26, 6):
        out = _plan_or_refuse(doc)
        if out is None:
            continue
        an, sol = out
        ops = Operators.from_solution(an, sol)
        for mode in MODES:
            res = run_trials(an, ops, mode, 3, 1, progress=False)
            if res["successes"] < res["trials"]:
                fails.append((doc["name"], mode, res["failures"]))
    assert len(fails) <= 3, fails


def test_corner_tasks_keep_the_block_outside_the_walls_at_the_start():
    for i in range(6):
        doc = corner_task(np.random.default_rng([3, i]), i)
        task = task_from_dict(doc)
        from pfplan.fcl_scene import check_start

        check_start(task)  # raises when the start is inside an obstacle


def test_slot_tasks_resolve_their_clearance():
    for i in range(8):
        doc = slot_task(np.random.default_rng([4, i]), i)
        clearance = (min(np.asarray(doc["environment"][1]["vertices"])[:, 0])
                     - max(np.asarray(doc["environment"][0]["vertices"])[:, 0]) - doc["moving"]["size"][0])
        u = doc["uncertainty"]["position"][0]
        step = doc.get("planning", {}).get("surface_step", 0.5) * 0.25 * u
        assert step <= clearance / 3 + 1e-9


def test_a_run_that_meets_a_repetitive_loop_replans_and_reaches_the_goal(monkeypatch):
    """On the chamfered slot the earlier rule's plan commands opposite motions over the
    chamfers; its runs chatter there. Without the escape the run ends in ``loop limit``;
    with it the executor re-plans from the loop without its operators and gets in."""
    import pfplan.loop_escapes as loop_escapes
    from models.runner import run_one

    an = analysis(str(ROOT / "tasks" / "chamfer_slot_2d.yaml"))
    ops = Operators.from_solution(an, plan(an.space, goal_ward=False, avoid_loops=False))
    draw = draw_trial(an.task, 1, 0)
    monkeypatch.setattr(loop_escapes, "MAX_ESCAPES", 0)
    stuck, _ = run_one(an, ops, "damping", draw)
    assert not stuck["success"] and stuck["reason"] == "loop limit"
    monkeypatch.setattr(loop_escapes, "MAX_ESCAPES", 3)
    rec, _ = run_one(an, ops, "damping", draw)
    assert rec["success"] and rec["loop_escapes"] >= 1 and rec["replans"] >= 1
