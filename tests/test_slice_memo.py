"""The six-dof run-time labels (pfplan/on_demand/slice_memo.py, pfplan/on_demand/six_dof_space.py) against the
full tests they stand for (issue 11, item 7).

* the slices' box tests kept by slice and translation, and poses' labels by lattice range, give the full test's
  labels along walks of the measured pose from a fraction of a micrometre to a third of U a step, with the
  identification's stepped poses round each (so the memo answers most pairs and is asked across its radii);
* the contact space's run-time labels (FCL asked only for rows with no contact bit) are its labels;
* a pressed reading's state kept per SP for the last reading is the state computed afresh, reading after reading.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pfplan.on_demand.slice_memo as slice_memo
from pfplan.on_demand.rotation_slices import RotationSlices



def _walk(rng, start: np.ndarray, U: np.ndarray, steps: int) -> list[np.ndarray]:
    """Poses from ``start`` (moved down onto the rim and into the chamfer), each step a random direction of
    length log-uniform in [1e-4, 0.3] U per dof (a part held still to one moving fast)."""
    q = start.copy()
    q[2] -= rng.uniform(1.0, 4.0) * U[2]
    out = []
    for _ in range(steps):
        size = 10.0 ** rng.uniform(-4.0, np.log10(0.3))
        q = q + rng.uniform(-1.0, 1.0, 6) * size * U
        out.append(q.copy())
    return out


def _stepped(q: np.ndarray, U: np.ndarray) -> np.ndarray:
    """``q`` and poses round it as the identification asks them: translations by 2 % of U, turns by 25 % and 100 %."""
    rows = [q]
    for frac, dofs in ((0.02, range(3)), (0.25, range(3, 6)), (1.0, range(3, 6))):
        for i in dofs:
            for sign in (-1.0, 1.0):
                p = q.copy()
                p[i] += sign * frac * U[i]
                rows.append(p)
    return np.array(rows)


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.integers(0, 2**31 - 1))
def test_the_run_time_labels_are_the_full_tests_labels_along_a_walk(peg_6dof_cells, monkeypatch, seed):
    task, scene, origin, cell = peg_6dof_cells
    slices = RotationSlices(task, scene.polytopes, origin, cell)
    tests = [0]
    test = slice_memo.SliceMemo._test

    def counted(self, *a):
        tests[0] += 1
        return test(self, *a)

    monkeypatch.setattr(slice_memo.SliceMemo, "_test", counted)
    rng = np.random.default_rng(seed)
    U = np.asarray(task.uncertainty.position, dtype=float)
    pairs = met = 0
    for q in _walk(rng, np.asarray(task.start.configuration, dtype=float), U, 40):
        Q = _stepped(q, U)
        kept = slices.labels(Q, run_time=True)
        full = slices.labels(Q)
        assert np.array_equal(kept, full)
        pairs += len(slices.slices_of(Q)[0])
        met += int(full.sum())
    assert met > 0  # the walk meets contacts
    assert tests[0] < pairs / 4  # the memo answered most (slice, translation) pairs


def test_the_contact_spaces_run_time_labels_are_its_labels(reduced_cube_plan):
    """Poses about the reduced cube's start, on its walls and inside them (no contact bit there: FCL decides
    the free bit)."""
    an, _ = reduced_cube_plan
    cs = an.cs
    rng = np.random.default_rng(7)
    U = cs.U
    corner = np.r_[np.zeros(3), np.zeros(3)]
    Q = np.vstack([np.asarray(an.task.start.configuration) + rng.uniform(-3, 3, (30, 6)) * U,
                   corner + rng.uniform(-4, 4, (60, 6)) * U])
    full = cs.labels(Q)
    assert np.array_equal(cs.labels(Q, run_time=True), full)
    assert (full == 0).any() and (full & 1).any() and (full > 1).any()  # inside, free, and in contact


def test_a_pressed_readings_state_kept_per_sp_is_the_state_computed_afresh(reduced_cube_plan):
    """Several readings at each of several poses (the SP found at each, the readings in turn), against the
    classification with the memo emptied before each call."""
    an, _ = reduced_cube_plan
    part = an.partition
    rng = np.random.default_rng(3)
    U = an.cs.U
    poses = [q for q in rng.uniform(-2, 2, (40, 6)) * U if part.sp_of(q) is not None][:12]
    assert len(poses) >= 6
    readings = [5.0 * v / np.linalg.norm(v) for v in rng.normal(size=(6, 6))]
    told_apart = 0
    for f in readings + readings[:2]:
        for q in poses + poses[:3]:
            got = part.classify(q, f)
            memo = part.__dict__.pop("_by_reading", None)
            fresh = part.classify(q, f)
            part.__dict__["_by_reading"] = memo
            assert got == fresh
    for q in poses:
        told_apart += len({None if s is None else s.name for s in (part.classify(q, f) for f in readings)}) > 1
    assert told_apart >= 3  # the readings lead to different states at one pose
