"""The six-dof turn guard and hybrid specs (pfplan/six_dof_turns.py, pfplan/six_dof_hybrid.py; issue 9).

The goal's turn range of tasks/peg_hole_6dof.yaml, from its rotation slices alone (no analysis: the slices
are the task's geometry): about each tilt axis the peg can rest on the floor up to the clearance over the
straight wall's height, about its axis up to what a square 12 mm turned in a 12.3 mm square allows; a turn
inside the range has a slice touching the floor and one outside has none. The guard and the hybrid specs
on the reduced cube's analysis are tested in tests/test_six_dof_runtime.py (tests/conftest.py's fixture).
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pfplan.fcl_scene import Scene
from pfplan.on_demand.rotation_slices import RotationSlices
from pfplan.partition_build import measurement_grid
from pfplan.six_dof_turns import TOLERANCE, _probe, _touches_goal, slice_turn_range
from pfplan.spec import load_task

ROOT = Path(__file__).resolve().parents[1]
PEG = ROOT / "tasks" / "peg_hole_6dof.yaml"


@pytest.fixture(scope="module")
def peg():
    """The peg task with its rotation slices (an analysis's ``task`` and ``cs.slices`` only) and the range."""
    task = load_task(PEG)
    origin, cell, _ = measurement_grid(task, 2.0)
    slices = RotationSlices(task, Scene.from_task(task).polytopes, origin, cell, sub=2)
    an = SimpleNamespace(task=task, cs=SimpleNamespace(slices=slices))
    return an, slice_turn_range(an)


def test_the_peg_rests_on_the_floor_up_to_the_turns_its_clearance_allows(peg):
    """Tilt about x or y: the peg (12 mm) stands in the 12.3 mm hole whose straight walls rise 9 mm above the
    floor (10 mm deep, 1 mm chamfer), so ``12 cos t + 9 sin t = 12.3``; about z a 12 mm square in a 12.3 mm
    square: ``6 (cos t + sin t) = 6.15``. The range is symmetric (the hole is) and within the bisection's
    tolerance of these (inside them: the bisection keeps the last turn that touched)."""
    an, (lo, hi) = peg

    def root(f, a=0.0, b=0.1):
        for _ in range(60):
            m = 0.5 * (a + b)
            a, b = (m, b) if f(m) < 0 else (a, m)
        return a

    tilt = root(lambda t: 12 * np.cos(t) + 9 * np.sin(t) - 12.3)
    spin = root(lambda t: 6 * (np.cos(t) + np.sin(t)) - 6.15)
    assert np.allclose(lo, -hi)
    assert np.all(hi[:2] <= tilt + 2e-4) and np.all(hi[:2] >= tilt - TOLERANCE - 2e-4), (hi, tilt)
    assert spin - TOLERANCE - 2e-4 <= hi[2] <= spin + 2e-4, (hi, spin)
    ws = np.asarray(an.task.workspace)[3:]
    assert np.all(hi < ws[:, 1])  # narrower than the workspace's +-0.05: the range bounds something


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 2), st.sampled_from([-1.0, 1.0]), st.one_of(st.floats(0.0, 0.9), st.floats(-9.0, -5.0).map(lambda e: 10.0 ** e)),
       st.floats(1.15, 2.0))
def test_a_turn_inside_the_range_touches_the_floor_and_one_outside_does_not(peg, axis, sign, inside, outside):
    """The slice at a turn about one axis inside the range has a piece on the floor; past it, none. ``inside`` is
    drawn from the whole range and, as often, from 1e-9 to 1e-5 of it (turns of about 3e-11 to 3e-7 rad, where
    the C-obstacles' flush faces are nearly coplanar hull facets: the next test)."""
    an, (lo, hi) = peg
    probe = _probe(an.cs.slices)
    floor = {[p.name for p in an.task.environment].index("floor")}
    end = hi[axis] if sign > 0 else lo[axis]
    at = np.zeros(3)
    at[axis] = inside * end
    assert _touches_goal(probe, floor, at)
    at[axis] = outside * end
    assert not _touches_goal(probe, floor, at)


def test_a_slice_at_a_tilt_of_a_few_nanoradians_still_has_the_floor(peg):
    """Found by the test above (``inside`` = 1.19e-7 of the range, a tilt of 4e-9 rad about x): before the fix
    in minkowski.obstacle_facets (nearly coplanar faces kept the first facet's points only) the floor's
    C-obstacle had a top face 12 mm wide instead of 52 mm, clipped away, and building the slice raised
    ValueError (tests/test_minkowski.py checks the faces themselves)."""
    an, _ = peg
    probe = _probe(an.cs.slices)
    floor = {[p.name for p in an.task.environment].index("floor")}
    assert _touches_goal(probe, floor, np.array([4e-9, 0.0, 0.0]))


def test_the_range_is_found_without_changing_the_slices_it_reads(peg):
    """The bisection builds its slices on a copy: the analysis's kept slices and hypotheses are as before."""
    an, _ = peg
    slices = an.cs.slices
    kept, keys = dict(slices.slices), list(slices.keys)
    slice_turn_range(an)
    assert slices.slices == kept and slices.keys == keys
