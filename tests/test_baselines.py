"""The baselines of pfplan compare in Drake: the spiral search finds a hole position control misses."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from conftest import ROOT, analysis
from pfplan.dofs import translation_W
from pfplan.trials import draw_trial

pytest.importorskip("pydrake")

PEG = str(ROOT / "tasks" / "peg_hole_2d.yaml")


def _draw_with_offset(an, offset):
    d = draw_trial(an.task, 1, 0)
    off = np.asarray(offset, float)
    return dataclasses.replace(d, offset=off, offset_W=translation_W(an.task.dofs, off))


def test_the_spiral_lands_beside_the_slot_searches_and_inserts():
    from models.baselines import insertion_direction, run_position, run_spiral

    an = analysis(PEG)
    assert insertion_direction(an) == pytest.approx([0.0, -1.0])
    draw = _draw_with_offset(an, [0.0007, 0.0])  # the slot 0.7 mm to the left of where it is believed
    rec = run_spiral(an, draw)
    assert rec["success"] and rec["reason"] is None, rec
    assert rec["phase"] == "insert"  # it had to search: the descent landed on the rim
    assert set(rec["contacts"]) >= {"bottom"}
    assert not run_position(an, draw)["success"]


def test_a_spiral_whose_radius_is_too_small_gives_up():
    from models.baselines import run_spiral

    an = analysis(PEG)
    task = an.task
    small = dataclasses.replace(task, control=dataclasses.replace(
        task.control, spiral=dataclasses.replace(task.control.spiral, radius=0.2)))
    rec = run_spiral(dataclasses.replace(an, task=small), _draw_with_offset(an, [0.0007, 0.0]))
    assert not rec["success"] and rec["reason"] == "search failed", rec
