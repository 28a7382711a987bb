"""pfplan/plan_io.py, plan_model.py, plan_schema.py: the plan file read, checked and written back."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from pfplan.errors import PlanFileError
from pfplan.run_operators import Operators
from pfplan.pipeline import solve
from pfplan.plan_io import dumps, plan_of, read_plan
from pfplan.plan_model import MalformedPlan
from pfplan.plan_schema import plan_from_document
from pfplan.spec import MODES, load_task

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = sorted((ROOT / "tests" / "data" / "golden").glob("*.plan.json"))
CORNER = ROOT / "tasks" / "block_corner_2d.yaml"


@pytest.mark.parametrize("path", GOLDEN, ids=lambda p: p.name)
def test_a_plan_file_read_and_written_again_is_the_same_bytes(path):
    task = load_task(ROOT / "tasks" / path.name.replace(".plan.json", ".yaml"))
    plan = read_plan(path, task)
    assert dumps(plan.to_document()) == path.read_text()


@pytest.fixture(scope="module")
def corner():
    from conftest import analysis

    an = analysis(str(CORNER))
    return an, solve(an)


def test_a_plan_made_now_is_the_plan_read_from_its_file(corner, tmp_path):
    an, sol = corner
    plan = plan_of(an, sol)
    path = tmp_path / "p.json"
    path.write_text(dumps(plan.to_document()))
    read = read_plan(path, an.task)
    assert read == plan
    with pytest.raises(TypeError):  # the plan cannot be changed in place
        read.solution.operators["OO"] = read.solution.operators["abO"]
    with pytest.raises(AttributeError):
        read.solution.operators["OO"].specs.damping.speed = 1.0
    # the executor gets the same operators from the file as from the solution (specs are written unrounded)
    a, b = Operators.from_solution(an, sol), Operators.from_plan(an, read)
    assert a.specs == b.specs and set(a.central) == set(b.central)
    assert all(np.allclose(a.central[s], b.central[s], atol=1e-8) for s in a.central)
    assert all(np.array_equal(a.masks[s], b.masks[s]) for s in a.masks)
    assert all(b.specs[s].of(m) is getattr(b.specs[s], m) for s in b.specs for m in MODES)


def _broken(doc: dict, *path, value=None, delete=False) -> dict:
    d = copy.deepcopy(doc)
    node = d
    for k in path[:-1]:
        node = node[k]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return d


@pytest.mark.parametrize("path, value, message", [
    (("solution", "operators"), [], "no solution.operators mapping"),
    (("solution", "operators", "OO", "central"), [1.0], "solution.operators.OO.central: expected 2 finite numbers"),
    (("solution", "operators", "OO", "specs", "hybrid", "speed"), -1, "solution.operators.OO.specs.hybrid.speed: "),
    (("solution", "operators", "OO", "specs", "stiffness"), None, "solution.operators.OO.specs.stiffness: missing"),
    (("solution", "loops"), [{"kind": "other", "states": []}], "solution.loops: expected entries with kind"),
    (("states", 0, "goal"), "no", "states[0].goal: expected true or false"),
    (("surfaces", "a", "normal"), [0.0, float("nan")], "surfaces.a.normal: expected 2 finite numbers"),
    (("resolution",), 2.0, "resolution: expected a number in (0, 1]"),
])
def test_a_malformed_field_is_named(path, value, message):
    doc = json.loads((ROOT / "tests" / "data" / "golden" / "block_corner_2d.plan.json").read_text())
    with pytest.raises(MalformedPlan) as err:
        plan_from_document(_broken(doc, *path, value=value), 2)
    assert str(err.value).startswith(message)


def test_read_plan_checks_the_task_before_the_fields(tmp_path):
    task = load_task(CORNER)
    doc = json.loads((ROOT / "tests" / "data" / "golden" / "peg_hole_2d.plan.json").read_text())
    p = tmp_path / "p.json"
    p.write_text(json.dumps(_broken(doc, "solution", delete=True)))
    with pytest.raises(PlanFileError, match="is a plan for task 'peg-hole-2d', not 'block-corner-2d'"):
        read_plan(p, task)
    own = json.loads((ROOT / "tests" / "data" / "golden" / "block_corner_2d.plan.json").read_text())
    p.write_text(json.dumps(_broken(own, "solution", delete=True)))
    with pytest.raises(PlanFileError, match=r"p.json: no solution.operators mapping; plan again$"):
        read_plan(p, task)
