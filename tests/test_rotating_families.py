"""Generated rotating peg-in-hole tasks (pfplan/rotating_families.py).

The family's measurement (members planned, trials per mode) is ``bench/rotating_families.py``;
here every generated document is a valid task with the drawn geometry and uncertainty, and the
start region is free; one member plans soundly or is refused with its reason (slow).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pfplan.rotating_families as rf
from pfplan.fcl_scene import Scene, check_start
from pfplan.spec import task_from_dict


def _across(part: dict) -> np.ndarray:
    return np.asarray(part["vertices"])[:, 0]


def _hole(doc: dict) -> tuple[float, float]:
    """(clearance, depth) read off the document's parts: the gap between the rim's and the far
    side's inner faces less the peg's width, and the bottom's top face below the rim."""
    rim, far, bottom = doc["environment"]
    width = doc["moving"]["size"][0]
    up = 1 if doc["dofs"][1] == "y" else 2
    top_of_bottom = bottom["position"][up] + bottom["size"][up] / 2
    return float(_across(far).min() - _across(rim).max() - width), -top_of_bottom


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), kind=st.sampled_from(sorted(rf.KINDS)), index=st.integers(0, 999))
def test_every_member_is_a_task_with_the_drawn_hole_uncertainty_and_a_free_start(seed, kind, index):
    doc = rf.peg_hole_task(kind, seed, index)
    task = task_from_dict(doc)  # raises on an invalid document
    assert task.dofs == rf.KINDS[kind] and task.rotational == (False, False, True)
    clearance, depth = _hole(doc)
    assert rf.CLEARANCE[0] - 1e-6 <= clearance <= rf.CLEARANCE[1] + 1e-6
    assert rf.HOLE_DEPTH[0] - 1e-6 <= depth <= rf.HOLE_DEPTH[1] + 1e-6
    u = np.asarray(task.uncertainty.position)
    assert u[0] == u[1]
    lo, hi = rf.U_OVER_CLEARANCE
    assert u[0] >= lo * clearance * (1 - 1e-3)
    if u[0] > hi * clearance * (1 + 1e-3):  # raised: only where the drawn U's grid was too large
        assert "raised from" in doc["summary"]
    assert rf.grid_cells(doc) <= rf.MAX_ROTATING_CELLS
    assert math.radians(rf.U_ROTATION_DEG[0]) - 1e-6 <= u[2] <= math.radians(rf.U_ROTATION_DEG[1]) + 1e-6
    assert rf.FRICTION[0] <= task.friction <= rf.FRICTION[1]
    (wlo, whi) = task.workspace[2]
    assert math.isclose(whi, 3 * u[2], rel_tol=1e-4) and math.isclose(wlo, -3 * u[2], rel_tol=1e-4)
    # the start, its spread's corners and those corners moved by 0.9 U in the translations are
    # outside every environment part (so a trial's offset cannot start the peg inside one)
    check_start(task)
    q0, spread = np.asarray(task.start.configuration), np.asarray(task.start.spread)
    reach = spread + 0.9 * np.array([u[0], u[1], 0.0])
    corners = np.array([q0 + np.array(s) * r for r in (spread, reach)
                        for s in itertools.product((-1, 1), repeat=3)])
    assert not Scene.from_task(task).colliding_many(corners).any()
    for k, (lo_, hi_) in enumerate(task.workspace):  # and inside the workspace
        assert (lo_ <= corners[:, k]).all() and (corners[:, k] <= hi_).all()


def test_a_family_is_reproducible_and_each_member_has_its_own_stream():
    docs = rf.rotating_family(3, 4, 2)
    assert docs == rf.rotating_family(3, 4, 2)
    assert [d["name"] for d in docs] == [f"peg-rz-{i:03d}" for i in range(4)] + ["peg-ry-000", "peg-ry-001"]
    # member i does not depend on how many members were asked for
    assert rf.rotating_family(3, 2, 1) == docs[:2] + docs[4:5]
    assert docs != rf.rotating_family(4, 4, 2)
    widths = {d["moving"]["size"][0] for d in docs}
    assert len(widths) == len(docs)


def test_the_ry_kind_is_the_rz_kind_in_the_vertical_plane():
    args = dict(width=0.008, clearance=0.0002, depth=0.004, chamfer_near=30.0, chamfer_far=None,
                chamfer_size=0.001, shoulder=0.003, start_across=-0.002, start_up=0.001, start_turn=0.004,
                u=0.0007, u_turn=0.02, friction=0.2, force_angle=0.15, name="t")
    rz, ry = rf.peg_hole_document("rz", **args), rf.peg_hole_document("ry", **args)
    swap = lambda v: [v[0], v[2], v[1]]  # noqa: E731
    for a, b in zip(rz["environment"], ry["environment"]):
        if a["shape"] == "convex":
            assert [swap(v) for v in a["vertices"]] == b["vertices"]
        else:
            assert swap(a["size"]) == b["size"] and swap(a["position"]) == b["position"]
    assert swap(rz["moving"]["size"]) == ry["moving"]["size"]
    assert list(rz["workspace"].values()) == list(ry["workspace"].values())
    # the chamfer: 1 mm across and 1/tan(30 deg) mm down on the near rim only
    rim = np.asarray(rz["environment"][0]["vertices"])[:, :2]
    inner = rim[:, 0].max()
    assert math.isclose(inner, -0.0041, abs_tol=1e-9)
    assert math.isclose(rim[np.isclose(rim[:, 0], inner)][:, 1].max(), -0.001 / math.tan(math.radians(30)),
                        abs_tol=1e-7)  # vertices are rounded to 0.1 um
    far = np.asarray(rz["environment"][1]["vertices"])[:, :2]
    assert far[:, 1].max() == pytest.approx(0.003) and far[:, 0].min() == pytest.approx(0.0041)


def test_the_uncertainty_is_raised_until_the_grid_fits(monkeypatch):
    free = rf.peg_hole_task("rz", 3, 0)  # 59,200 cells
    monkeypatch.setattr(rf, "MAX_ROTATING_CELLS", 40_000)
    raised = rf.peg_hole_task("rz", 3, 0)
    assert raised["uncertainty"]["position"][0] > free["uncertainty"]["position"][0]
    assert rf.grid_cells(raised) <= rf.MAX_ROTATING_CELLS
    assert "raised from" in raised["summary"] and "raised from" not in free["summary"]
    monkeypatch.setattr(rf, "MAX_ROTATING_CELLS", 5_000)  # below the floor of the turn's 24 cells
    with pytest.raises(ValueError, match="MAX_ROTATING_CELLS"):
        rf.peg_hole_task("rz", 3, 0)


def test_the_surface_step_samples_the_clearance_twice():
    for c, u in [(1e-4, 5e-4), (3e-4, 9e-4), (2e-4, 1.2e-3)]:
        step = rf.surface_step_for(c, u)
        sampling = (step if step is not None else 0.5) * rf.CELL_IN_U * u
        assert sampling <= c / 2 + 1e-12
    assert rf.surface_step_for(1e-4, 3e-4) is None  # 0.5 x 0.25 x 0.3 mm < 0.05 mm already


@pytest.mark.slow
def test_a_member_plans_soundly_or_is_refused_and_reaches_the_goal_in_every_mode():
    from models.runner import run_one
    from pfplan.errors import PfplanError
    from pfplan.pipeline import analyse, solve
    from pfplan.run_operators import Operators
    from pfplan.solution import soundness
    from pfplan.spec import MODES
    from pfplan.trials import draw_trial

    doc = rf.rotating_family(1, 5)[4]
    try:
        an = analyse(task_from_dict(doc))
        sol = solve(an)
    except PfplanError as exc:
        assert str(exc) and "\n" not in str(exc)
        return
    assert soundness(an.space, sol) == []
    ops = Operators.from_solution(an, sol)
    for k, mode in enumerate(MODES):
        rec, _ = run_one(an, ops, mode, draw_trial(an.task, 1, k))
        assert rec["success"], (mode, rec["reason"], rec["states"][-8:])
