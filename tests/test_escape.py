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
