"""The run-time label cells (pfplan/label_cells.py) answer as the full computation does, and a trial with
them is the trial without them."""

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


_CORNERS = 0.999 * np.array([[-1.0, 1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, -1.0]])


@pytest.mark.parametrize("task", ["peg_hole_2d", "chamfer_slot_2d"])
def test_memo_labels_are_the_full_computations(task, monkeypatch):
    cs = analysis(str(ROOT / "tasks" / f"{task}.yaml")).partition.cs
    walks = _walks(cs, seed=7)
    monkeypatch.setattr(contact_space, "RUNTIME_MEMO", False)
    full = [[cs.label_margin(q) for q in walk] for walk in walks]
    monkeypatch.setattr(contact_space, "RUNTIME_MEMO", True)
    rng = np.random.default_rng(3)
    asked = 0
    for walk, reference in zip(walks, full):
        for q, (label, margin_full) in zip(walk, reference):
            got, margin = cs.label_margin(q)
            assert got == label == int(cs.labels(q[None])[0])
            # the margin is certified: points within it have the label
            if margin > 0:
                near = q + np.vstack([_CORNERS[:, :len(q)], rng.uniform(-1.0, 1.0, (6, len(q)))]) * margin * cs.U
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
def test_cells_give_the_full_bits_at_distance_one_and_cell_edges(task):
    """Points at a Chebyshev distance of about 1 from a sample (1 - 1e-3 to 1 + 1e-3, and exactly 1), on and
    off a cell's edges, each in a fresh table and in one table for all: the bits and a certified margin."""
    from pfplan.label_cells import HALF, CellLabels

    cs = analysis(str(ROOT / "tasks" / f"{task}.yaml")).partition.cs
    rng = np.random.default_rng(5)
    lo, hi = cs._sample_bounds
    shared = CellLabels(lo, hi, cs._samples_by_first, contact_space.MARGIN_SAFETY)
    points = []
    for hyp in cs.hypotheses[1:]:
        if not len(hyp.points):
            continue
        for _ in range(60):
            p = hyp.points[rng.integers(len(hyp.points))] / cs.U
            u = rng.uniform(-1.0, 1.0, len(cs.U))
            u[rng.integers(len(u))] = rng.choice([-1.0, 1.0])  # a max-norm unit vector
            for r in (1.0 - 1e-3, 1.0, 1.0 + 1e-3, 1.0 + rng.uniform(0.0, 2 * HALF)):
                points.append(p + r * u)
            edge = np.round((p + u) / (2 * HALF)) * (2 * HALF)  # a cell corner near distance 1
            points.extend([edge, edge + 1e-12, edge - 1e-12])
    assert len(points) >= 1000
    for x in points:
        full = cs._contact_bits(x)[0]
        for table in (shared, CellLabels(lo, hi, cs._samples_by_first, contact_space.MARGIN_SAFETY)):
            got = table.label_margin_of(x.tolist())
            if got is None:  # on a cell's edge by rounding: the caller computes it in full
                continue
            assert got[0] == full
            if got[1] > 0:
                near = x + np.vstack([_CORNERS[:, :len(x)], rng.uniform(-1.0, 1.0, (4, len(x)))]) * got[1]
                assert all(cs._contact_bits(y)[0] == full for y in near)


def test_a_full_table_starts_afresh(monkeypatch):
    """With room for three cells the table is cleared when full, and the labels stay the full computation's."""
    import pfplan.label_cells as label_cells

    monkeypatch.setattr(label_cells, "MAX_CELLS", 3)
    cs = analysis(str(ROOT / "tasks" / "chamfer_slot_2d.yaml")).partition.cs
    lo, hi = cs._sample_bounds
    table = label_cells.CellLabels(lo, hi, cs._samples_by_first, contact_space.MARGIN_SAFETY)
    walk = _walks(cs, seed=9, walks=2, steps=40)
    for q in np.vstack(walk):
        x = q / cs.U
        got = table.label_margin_of(x.tolist())
        assert got is None or got[0] == cs._contact_bits(x)[0]
        assert len(table._cells) <= 3
