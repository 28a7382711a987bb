"""Task files: bad input gets one clear line and a non-zero exit, never a traceback."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from conftest import ROOT
from pfplan.cli import main

BASE = yaml.safe_load((ROOT / "tasks" / "block_corner_2d.yaml").read_text())


def _write(tmp_path: Path, data) -> str:
    p = tmp_path / "task.yaml"
    p.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return str(p)


def _edit(**changes):
    d = yaml.safe_load(yaml.safe_dump(BASE))
    for key, value in changes.items():
        node = d
        parts = key.split("__")
        for k in parts[:-1]:
            node = node[int(k)] if isinstance(node, list) else node[k]
        last = parts[-1]
        if isinstance(node, list):
            node[int(last)] = value
        else:
            node[last] = value
    return d


CASES = [
    ("unknown key", _edit(colour="red"), "colour: unknown key"),
    ("wrong length", _edit(start__configuration=[0.1, 0.03, 0.0]), "start.configuration"),
    ("unknown dof", _edit(dofs=["x", "q"]), "unknown dof"),
    ("repeated dof", _edit(dofs=["x", "x"]), "repeated"),
    ("negative size", _edit(moving__size=[0.04, -0.04, 0.04]), "moving.size"),
    ("goal names an unknown part", _edit(goal={"contacts": ["floor", "ceiling"]}), "goal.contacts"),
    ("start inside an obstacle", _edit(start={"configuration": [0.10, -0.005], "spread": [0.001, 0.001]}),
     "inside 'floor'"),
    ("flat convex part", _edit(moving={"name": "block", "shape": "convex",
                                       "vertices": [[0, 0, 0], [0.04, 0, 0], [0, 0.04, 0], [0.04, 0.04, 0]]}),
     "enclose a volume"),
    ("not YAML", "name: [unclosed\n  dofs: {", "not a YAML file"),
    ("not a mapping", "- just\n- a list\n", "expected a YAML mapping"),
    ("force angle too large", _edit(uncertainty={"position": [0.003, 0.003], "force_magnitude": 0.5,
                                                 "force_angle": 1.2}), "uncertainty.force_angle"),
    ("empty goal", _edit(goal={}), "goal: missing contacts or region"),
    ("goal region of an unknown dof", _edit(goal={"region": {"z": [0, 1]}}), "goal.region.z: unknown key"),
    ("goal region reversed", _edit(goal={"region": {"x": [0.01, 0.0]}}), "goal.region.x: expected low < high"),
    ("goal region not a range", _edit(goal={"region": {"x": 0.01}}), "goal.region.x"),
    ("scale on a box", _edit(moving__scale=0.001), "moving.scale: not used by shape 'box'"),
]


@pytest.mark.parametrize("what,data,needle", CASES, ids=[c[0] for c in CASES])
def test_check_refuses_bad_tasks_with_one_line(tmp_path, capsys, what, data, needle):
    path = _write(tmp_path, data)
    before = Path(path).read_text()
    code = main(["check", path])
    err = capsys.readouterr().err
    assert code != 0
    assert needle in err
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err
    assert Path(path).read_text() == before  # nothing the user wrote is touched


def test_check_accepts_the_shipped_tasks(capsys):
    for p in sorted((ROOT / "tasks").glob("*.yaml")):
        assert main(["check", str(p)]) == 0
    assert "ok:" in capsys.readouterr().out


def test_a_region_goal_alone_or_with_contacts_is_read_per_dof(tmp_path):
    from pfplan.spec import load_task

    task = load_task(_write(tmp_path, _edit(goal={"region": {"y": [-0.001, 0.002]}})))
    assert task.goal.contacts == () and task.goal.region == ((-math.inf, math.inf), (-0.001, 0.002))
    both = load_task(_write(tmp_path, _edit(goal={"contacts": ["floor"], "region": {"x": [0.0, 0.01]}})))
    assert both.goal.contacts == ("floor",) and both.goal.region == ((0.0, 0.01), (-math.inf, math.inf))


def test_a_region_goal_marks_the_states_whose_every_allowed_configuration_lies_in_it(tmp_path):
    """The corner with its goal as a region around the corner instead of contacts: the same goal states
    (pressed into both walls), and a region that only the floor satisfies gives floor states too."""
    from conftest import analysis
    from pfplan.goals import region_holds
    from pfplan.spec import load_task

    contacts = analysis(str(ROOT / "tasks" / "block_corner_2d.yaml"))
    region = analysis(_write(tmp_path, _edit(goal={"region": {"x": [-0.0005, 0.0005], "y": [-0.0005, 0.0005]}})))
    goals = lambda an: sorted(s.name for s in an.partition.states if s.goal)  # noqa: E731
    assert goals(region) == goals(contacts) == ["abAB"]
    floor = analysis(_write(tmp_path / "..", _edit(goal={"region": {"y": [-0.0005, 0.0005]}})))
    assert "abAB" in goals(floor) and "aA" in goals(floor) and "bB" not in goals(floor)
    task = load_task(_write(tmp_path, _edit(goal={"region": {"y": [-0.0005, 0.0005]}})))
    assert region_holds(task, [0.05, 0.0003]) and not region_holds(task, [0.05, 0.0008])
    assert region_holds(task, [0.05, 0.0008], offset_W=[0.0, 0.0006, 0.0])  # the region moves with the parts
