"""pfplan/dofs.py, pfplan/naming.py, pfplan/stillness.py, pfplan/outcomes.py: the shared vocabulary."""

import doctest
import json

import numpy as np
import pytest

import pfplan.dofs
import pfplan.naming
import pfplan.stillness
from pfplan.dofs import ALL_DOFS, TRANSLATIONS, translation_W, world_axis
from pfplan.outcomes import Outcome
from pfplan.stillness import StillWatch


@pytest.mark.parametrize("module", [pfplan.dofs, pfplan.naming, pfplan.stillness])
def test_examples(module):
    assert doctest.testmod(module).failed == 0


def test_world_axes_of_translations_only():
    assert [world_axis(d) for d in TRANSLATIONS] == [0, 1, 2]
    with pytest.raises(ValueError, match="not a translation"):
        world_axis("rz")
    assert set(TRANSLATIONS) < set(ALL_DOFS)
    assert translation_W(("y", "rx"), [0.5, 9.0]).tolist() == [0.0, 0.5, 0.0]


def test_a_move_beyond_the_tolerance_restarts_the_watch():
    w = StillWatch(tol=0.1, duration=1.0)
    assert not w.update(0.0, np.zeros(2))
    assert not w.update(0.9, np.array([0.2, 0.0]))  # moved: settled again at 0.9
    assert not w.update(1.5, np.array([0.2, 0.0]))
    assert w.update(2.0, np.array([0.25, 0.05]))
    w.reset()
    assert not w.update(5.0, np.array([0.25, 0.05]))


def test_outcomes_are_their_strings_in_json():
    assert json.dumps({Outcome.JAM: Outcome.LOOP_LIMIT}) == '{"jam": "loop limit"}'
    assert Outcome.SUCCESS == "success" and f"{Outcome.REPLAN_FAILED}" == "replan failed"
