"""The run-time label memo (pfplan/label_memo.py) answers as the full computation does, and a trial with
it is the trial without it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import pfplan.contact_space as contact_space
from tests.conftest import analysis

ROOT = Path(__file__).resolve().parents[1]


def _walks(cs, seed: int, walks: int = 30, steps: int = 60) -> list[np.ndarray]:
    """Random walks (steps, n) in ``q`` starting near the C-surfaces' samples (within about 1.5 U), with
    steps of 0.002 to 0.3 U, as the executor's measured poses move between decisions and more."""
    rng = np.random.default_rng(seed)
    samples = np.vstack([h.points for h in cs.hypotheses[1:] if len(h.points)])
    out = []
    for _ in range(walks):
        start = samples[rng.integers(len(samples))] + rng.uniform(-1.5, 1.5, len(cs.U)) * cs.U
        scale = 10 ** rng.uniform(-2.7, -0.5)
        out.append(start + np.cumsum(rng.normal(0.0, scale, (steps, len(cs.U))), axis=0) * cs.U)
    return out


@pytest.mark.parametrize("task", ["peg_hole_2d", "chamfer_slot_2d"])
def test_memo_labels_are_the_full_computations(task, monkeypatch):
    cs = analysis(str(ROOT / "tasks" / f"{task}.yaml")).partition.cs
    walks = _walks(cs, seed=7)
    monkeypatch.setattr(contact_space, "RUNTIME_MEMO", False)
    full = [[cs.label_margin(q) for q in walk] for walk in walks]
    monkeypatch.setattr(contact_space, "RUNTIME_MEMO", True)
    asked = 0
    for walk, reference in zip(walks, full):
        for q, (label, margin_full) in zip(walk, reference):
            got, margin = cs.label_margin(q)
            assert got == label == int(cs.labels(q[None])[0])
            # the margin is certified: points within it have the label (and it is never beyond the full one's)
            assert margin <= margin_full + 1e-12
            if margin > 0:
                near = q + np.array([[-1.0, 1.0], [1.0, -1.0], [0.999, 0.999]])[:, :len(q)] * margin * cs.U
                assert (cs.labels(near) == label).all()
            asked += 1
    assert asked == 30 * 60


@pytest.mark.parametrize("mode", ["damping", "hybrid"])
def test_a_trial_with_the_memo_is_the_trial_without(mode, monkeypatch):
    """The same trial (peg_hole_2d, its default plan, seed 3 trial 0) with the run-time memo and with the
    full label computation: the same record and the same log, sample for sample."""
    from models.runner import operators_for, run_one
    from pfplan.trials import draw_trial

    an = analysis(str(ROOT / "tasks" / "peg_hole_2d.yaml"))
    ops = operators_for(an, None)
    draw = draw_trial(an.task, 3, 0)
    runs = []
    for memo in (False, True):
        monkeypatch.setattr(contact_space, "RUNTIME_MEMO", memo)
        an.partition._labels_near.clear()  # the partition's own memo starts afresh for each
        rec, log = run_one(an, ops, mode, draw)
        rec.pop("wall_time")
        runs.append((rec, log))
    (a, log_a), (b, log_b) = runs
    assert a == b and a["states"]
    for key in ("t", "q", "f_meas", "f_true", "directions"):
        assert np.array_equal(getattr(log_a, key), getattr(log_b, key), equal_nan=True), key
    assert log_a.states == log_b.states


@pytest.mark.parametrize("task", ["peg_hole_2d", "chamfer_slot_2d"])
def test_near_samples_give_the_full_searchs_distance(task):
    """A distance searched among the samples kept near the last point is the full search's, bit for bit,
    for moves from nothing to beyond the kept radius."""
    from pfplan.label_memo import LabelMemo

    cs = analysis(str(ROOT / "tasks" / f"{task}.yaml")).partition.cs
    rng = np.random.default_rng(11)
    lo, hi = cs._sample_bounds
    by_first = cs._samples_by_first
    checked = 0
    for h, hyp in enumerate(cs.hypotheses):
        if len(hyp.points) < 2:
            continue
        for _ in range(150):
            memo = LabelMemo(len(cs.hypotheses), lo, hi, contact_space.MARGIN_SAFETY)
            x0 = hyp.points[rng.integers(len(hyp.points))] / cs.U + rng.uniform(-1.4, 1.4, len(cs.U))
            x1 = x0 + rng.uniform(-1.0, 1.0, len(cs.U)) * rng.uniform(0.0, 0.8)
            for x in (x0, x1):
                assert memo.chebyshev(x, x.tolist(), h, by_first[h]) == cs._chebyshev(x, h)
            checked += 1
    assert checked >= 300
