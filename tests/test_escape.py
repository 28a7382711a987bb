"""Run-time loop escape: a loop met again after re-planning gets one command for its states."""
from __future__ import annotations

import numpy as np
import pytest

from pfplan.executor import Executor
from pfplan.families import family
from pfplan.pipeline import analyse, solve
from pfplan.run_operators import Operators
from pfplan.spec import task_from_dict


@pytest.fixture(scope="module")
def rim_task():
    """slot-014 of the seed-1 family: a 10.4 mm peg, 0.98 mm clearance, U = 2.31 mm, one
    30 deg chamfer; a peg on the right rim chattered between ``deE`` and ``bdeE`` in hybrid."""
    doc = next(d for d in family(1, 26, 6) if d["name"] == "slot-014")
    an = analyse(task_from_dict(doc))
    return an, Operators.from_solution(an, solve(an))


def test_a_loop_met_again_is_commanded_alike(rim_task):
    an, ops = rim_task
    ex = Executor(an, ops.copy(), "hybrid")
    on_rim = {"deE": np.array([2.14e-3, -2e-5]), "bdeE": np.array([1.25e-3, -2e-5])}
    force = np.array([0.0, 2.0])  # pressed on the rim, straight up
    for name, q in on_rim.items():
        assert an.partition.classify(q, force).name == name
    t = 0.0
    for _ in range(4 * (an.task.control.loop_limit + 1)):
        for name, q in on_rim.items():
            for _ in range(2):  # confirmed after two readings
                t += 0.01
                d = ex.decide(t, q, force)
    assert d.outcome is None and ex.outcome is None
    assert len(ex.escapes) >= 2
    a, b = ex.ops.central["deE"], ex.ops.central["bdeE"]
    assert np.allclose(a, b)
    j = int(an.partition.dirs.nearest(a)[0])
    assert not an.space.bad("deE")[j] and not an.space.bad("bdeE")[j]
    # the shared command slides the peg towards the slot (left), pressing on the rim
    assert a[0] < 0 and a[1] < 0


def test_an_escape_first_forbids_the_way_the_part_went_where_the_model_sees_none(corner):
    """The part going back and forth between two states the model has no way between (here two free
    states of block_corner_2d, as peg-rz-002's peg turned across states at the hole's bottom between two
    decisions): the escape's first re-plan forbids, in each, every direction along the way the part went
    into the other (the model's own ways between them are none), then the usual forbids follow."""
    from pfplan.errors import NoPlanError
    from pfplan.loops import ways_into

    an = corner
    part = an.partition
    a, b = "abO", "OO"
    assert not ways_into(an.space, a, {b}).any() and not ways_into(an.space, b, {a}).any()
    q = {s: part.sp_configuration(an.space.state(s).sp) for s in (a, b)}
    asked = []

    class NoPlans:  # records each re-plan's forbid; no plan exists
        def operators(self, an_, name, forbid=None):
            asked.append(forbid)
            raise NoPlanError("none")

    ops = Operators.from_solution(an, solve(an))
    ops.plan_memo = NoPlans()
    ex = Executor(an, ops, "damping")
    t = 0.0
    while not ex.escapes and t < 10.0:
        for s in (a, b):
            for _ in range(2):
                t += 0.01
                ex.decide(t, q[s], np.zeros(2))
    assert ex.escapes and len(asked) == 4  # the way along, then ways back, the loop's sets, the last state's
    first, ways_back = asked[0], asked[1]
    for s, other in ((a, b), (b, a)):
        way = (q[other] - q[s]) * an.cs.scales
        along = part.dirs.vectors @ (way / np.linalg.norm(way)) > 1e-9
        assert first[s][along].all() and not ways_back[s][along].all()
        assert np.array_equal(first[s], ways_back[s] | along)
