"""A plan file round trip through the executor: written with plan_io, read back, and driven
by the measurements of a damper rollout (tests/damper_world.py) from the task's start, the
executor commands the directions and specs the file holds, and reaches the goal."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import ROOT, analysis
from damper_world import DamperWorld
from pfplan.executor import Executor
from pfplan.pipeline import solve
from pfplan.plan_io import dumps, plan_document, read_plan, write_plan
from pfplan.run_operators import Operators


@pytest.mark.parametrize("task", ["block_corner_2d.yaml", "peg_hole_2d.yaml"])
@pytest.mark.parametrize("seed", [0, 1])
def test_a_plan_read_back_drives_the_executor_with_its_own_directions_to_the_goal(task, seed, tmp_path):
    an = analysis(str(ROOT / "tasks" / task))
    doc = plan_document(an, solve(an))
    path = tmp_path / "plan.json"
    write_plan(doc, path)
    back = read_plan(path, an.task)
    assert back.to_document() == json.loads(dumps(doc))
    planned = back.solution.operators
    ex = Executor(an, Operators.from_plan(an, back), "damping")
    rng = np.random.default_rng(seed)
    world = DamperWorld(an, np.asarray(an.task.start.configuration), (), (2 * rng.random(an.task.n) - 1) * an.cs.U)
    delta, commanded, t = None, set(), 0.0
    for _ in range(4000):
        d = ex.decide(t, *world.observe())
        if d.outcome is not None:
            break
        if d.direction is not None:  # a SOLGraph state: its direction and spec, as the file says
            assert np.array_equal(d.direction, planned[d.state].central)
            assert d.spec == planned[d.state].specs.damping
            delta = d.direction
            commanded.add(d.state)
        if delta is not None:
            world.step(delta, 0.05 * float(np.min(an.cs.U)))
        t += 0.01
    assert d.outcome == "success", (d.outcome, ex.sequence)
    assert ex.replans == 0 and len(commanded) >= 2
    entered = [s for _, s in ex.sequence]
    assert set(entered) <= set(back.solution.states) and entered[-1] in back.solution.states
    assert an.space.state(entered[-1]).goal
