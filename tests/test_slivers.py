"""Run-time SPs of labels the grid does not hold (pfplan/pfstates.py, ``Partition._sp_of_cell_search``).

Two members of the 2-dof family of seed 2 (``pfplan.families.family(2, 26, 6)``), at readings of trials that failed
on branch ``filt13`` (BENCHMARKS.md, branch ``fam13``): where the measured pose's label is a sliver thinner than a
grid cell, the SP is one of the cell's neighbours, and no goal state is taken from a neighbour that drops one of the
label's hypotheses.
"""

from __future__ import annotations

import numpy as np
import pytest


def _member(name: str):
    from pfplan.families import family
    from pfplan.pipeline import analyse
    from pfplan.spec import task_from_dict

    return analyse(task_from_dict({d["name"]: d for d in family(2, 26, 6)}[name]))


@pytest.fixture(scope="module")
def slot001():
    return _member("slot-001")


@pytest.fixture(scope="module")
def slot025():
    return _member("slot-025")


def _cells_away(part, sp: int, q: np.ndarray) -> float:
    """Grid cells (Chebyshev) from ``q`` to the nearest cell centre of SP ``sp``."""
    return float(np.min(np.max(np.abs(part.sp_cells(sp) - q) / part.cell, axis=1)))


def test_a_sliver_label_takes_a_neighbouring_sp_not_the_one_of_that_label_far_away(slot001):
    """slot-001, damping trial 1: the peg on the left rim, measured 4.9 mm left of the slot's centre line and 4.33 mm
    up. Its label ``abcd`` (the box reaching the slot's far wall and chamfer, not the step beyond) lies between the
    grid's ``ab`` and ``abcde`` cells; the grid's only ``abcd`` SP is 8 mm below, above the slot's bottom, and the
    earlier rule took it: ``abcdA``, whose operator (-118 deg) sent the peg back along the rim, to the loop limit in
    every mode (trials 1, 2, 3)."""
    part = slot001.partition
    f = np.array([0.03, 4.4])
    for x in (-5.07, -4.9, -4.6, -4.3):
        q = np.array([x, 4.33]) * 1e-3
        label = part.label_of(q)
        assert label not in {sp.label for sp in part.sps if _cells_away(part, sp.index, q) <= 3}  # a sliver
        s = part.classify(q, f, exact=True)
        assert s is not None and _cells_away(part, s.sp, q) <= 1, (x, s)
        assert part.sps[s.sp].label & label == label  # the neighbour holds every hypothesis of the label
        assert s.name == "abcdeAE"


def test_no_goal_state_from_a_neighbour_that_drops_a_hypothesis_of_the_label(slot025):
    """slot-025, trial 12 (every mode): the peg on the left rim, measured 3.35 mm low; the box reaches the rim and
    the bottom at once (``abf``, 37 um of y between the grid's ``ab`` and ``bf``). Pressed straight up, the reading
    fits the rim as well as the bottom: no goal. The earlier rule found no SP for it and the executor's snapping took
    the bottom's ``bfF``, "goal not confirmed"."""
    from pfplan.identification import classify_reading

    part = slot025.partition
    q, f = np.array([-3.74e-3, -3.35e-3]), np.array([0.12, 3.23])
    s = classify_reading(slot025, q, f)
    assert s is not None and not s.goal, s
    assert s.name == "abA"
    # the label's own SP would hold both readings: one of the bottom alone is still the goal
    assert part.classify(np.array([-3.74e-3, -3.45e-3]), f).goal


def test_a_goal_state_of_a_neighbour_dropping_a_hypothesis_is_passed_over(slot025):
    """The same reading with the bottom's SP ranked first among the sliver's neighbours (as where its cell is the
    nearer): its goal state ``bfF`` is passed over for the rim's ``abA``; with every neighbour a goal, no state."""
    part = slot025.partition
    q, f = np.array([-3.74e-3, -3.35e-3]), np.array([0.12, 3.23])
    bf, ab = (next(sp.index for sp in part.sps if sp.name == n) for n in ("bf", "ab"))
    key = (part.label_of(q), tuple(part._cell_index(q)))
    kept = part._sp_of_cell.get(key)
    try:
        part._sp_of_cell[key] = ((bf, False), (ab, False))
        assert part.classify(q, f, exact=True).name == "abA"
        part._sp_of_cell[key] = ((bf, False),)
        assert part.classify(q, f, exact=True) is None
        part._sp_of_cell[key] = ((bf, True),)  # a neighbour holding the label's hypotheses may give the goal
        assert part.classify(q, f, exact=True).name == "bfF"
    finally:
        part._sp_of_cell.pop(key, None)
        if kept is not None:
            part._sp_of_cell[key] = kept


@pytest.mark.slow  # one analysis of peg_tilt_3dof, about 20 s
def test_a_task_with_a_turn_keeps_the_earlier_rule():
    """peg_tilt_3dof, damping trial 21 of seed 1: pressed, the peg's label 164689 at grid cell (28, 11, 23) is held by
    no cell within 3. With a turn the earlier rule stands (no SP: the identification's compliance steps find the
    state, ``dfhD_3`` and then the goal); the neighbours' superset SP (``defghiDE_2``) was held to the timeout."""
    from pathlib import Path

    from conftest import analysis

    part = analysis(str(Path(__file__).resolve().parents[1] / "tasks" / "peg_tilt_3dof.yaml")).partition
    assert part._sp_of_cell_search([28, 11, 23], 164689) == ()


def test_a_goal_reading_is_asked_back_along_its_force_by_the_contacts_give(slot025):
    """slot-025, hybrid trial 12: the peg on the left rim, pressed with 9.5 N, measured 3.40 mm low; its box misses the
    rim by 25 um (the true pose 46 um inside U, the rim's give 50-80 um) and the rigid label is the bottom's ``bf``.
    Moved back along the reaction by the give its label is the sliver ``abf`` (rim or bottom): no goal (the earlier
    identification claimed ``bfF``, "goal not confirmed"). Measured 0.1 mm lower, no give reaches the rim: the goal."""
    from pfplan.identification import classify_reading

    f = np.array([0.116, 9.53])
    assert slot025.space.classify(np.array([-3.7212e-3, -3.40069e-3]), f).name == "bfF"  # the rigid reading
    s = classify_reading(slot025, np.array([-3.7212e-3, -3.40069e-3]), f)
    assert s is not None and not s.goal, s
    assert classify_reading(slot025, np.array([-3.7212e-3, -3.50069e-3]), f).name == "bfF"
