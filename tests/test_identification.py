"""Run-time identification (pfplan/identification.py): a pressed reading asked back along its force (six dofs; with a turn, in a goal state).

The readings are those of square-peg-006 of the six-dof family (``pfplan.six_dof_families.family(1, 8)``),
damping trial 12 of seed 1, recorded on main ``a6607bf`` from 2.15 to 2.70 s, with the true pose of each: the peg
lay on the floor, its measured pose 0.46 mm (0.92 U) low, and the run ended at the loop limit, its readings
fitting the four walls' SP at one decision and the floor's the next (BENCHMARKS.md, branch ``floor9``).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

READINGS = Path(__file__).resolve().parent / "data" / "readings" / "square_peg_006_damping_12.json"
#: the peg's true z (m) below which it rests on the hole's floor (at -10.640 mm: upright contact; 0.02 mm of give)
ON_FLOOR = -0.01062
#: (m) the give of a face pressed on a face with 4-5 N in the simulated contact: 0.03-0.06 mm
GIVE = (2.5e-5, 5e-5, 1e-4)


@pytest.fixture(scope="module")
def member006():
    from pfplan.pipeline import analyse
    from pfplan.six_dof_families import family
    from pfplan.spec import task_from_dict

    return analyse(task_from_dict(family(1, 8)[6]))


def _readings():
    doc = json.loads(READINGS.read_text())
    rows = doc["readings"]
    return [(r[0], np.array(r[1:7]), np.array(r[7:13]), np.array(r[13:19])) for r in rows]


@pytest.mark.slow
def test_a_peg_pressed_on_the_floor_and_measured_low_is_classified_with_the_floor(member006):
    """Every reading taken with the peg on the floor that lands in a state holding the floor once its pose is moved
    back along the force by the contacts' give (``GIVE``) is classified in such a state (all 41 taken on the floor;
    main put 29 of them in the walls' SP: ``abcdABCD_5``, ``abcdCD_3``, ``abcdC``, ...). No reading's state drops a
    hypothesis of the SP the rigid classification gives."""
    from pfplan.identification import classify_reading

    an = member006
    part, space = an.partition, an.space

    def holds_floor(state) -> bool:
        return any("floor" in an.cs.hypotheses[h].parts for h in part.sps[state.sp].hypotheses)

    asked = lifted = 0
    for t, q, f, true in _readings():
        rigid = space.classify(q, f)
        got = classify_reading(an, q, f)
        if rigid is not None:
            assert got is not None and set(part.sps[rigid.sp].hypotheses) <= set(part.sps[got.sp].hypotheses), t
        if rigid is None or rigid.null_force or true[2] > ON_FLOOR:
            continue
        out = f / np.linalg.norm(f) / an.cs.scales
        back = [space.classify(q + depth * out, f) for depth in GIVE]
        if not any(s is not None and holds_floor(s) for s in back):
            continue
        asked += 1
        lifted += not holds_floor(rigid)
        assert holds_floor(got), (t, rigid.name, got.name)
    assert asked >= 20 and lifted >= 10  # the recording holds the case: the rigid box missed the floor


def test_with_a_turn_a_pressed_goal_reading_whose_box_just_misses_a_wall_is_not_the_goal():
    """peg_hole_3dof: at the measured pose (-0.06 mm, -2.56 mm, 60.4 mrad), a reading along the mean of the goal
    state ``egiGI``'s normals fits that goal state; moved back along it by 0.1-0.2 mm (the give of a pressed contact)
    the box also meets ``e``, whose cone holds the reading too, so the part may be pressing a wall short of the goal:
    the state taken is the grown SP's, not a goal state. A null reading there is left as the planner classifies it."""
    from conftest import ROOT, analysis
    from pfplan.identification import GOAL_SINK, SINK, classify_reading

    an = analysis(str(ROOT / "tasks" / "peg_hole_3dof.yaml"))
    q, f = np.array([-6.0e-5, -2.56e-3, 0.060388]), np.array([-2.123, 2.082, -0.396])
    rigid = an.space.classify(q, f)
    assert rigid.name == "egiGI" and rigid.goal
    s = classify_reading(an, q, f)
    labels = an.partition.sps
    assert not s.goal and set(labels[rigid.sp].hypotheses) < set(labels[s.sp].hypotheses)
    assert GOAL_SINK[: len(SINK)] == SINK and max(GOAL_SINK) <= 2e-4
    null = classify_reading(an, q, np.zeros(3))
    assert null.name == an.space.classify(q, np.zeros(3)).name
