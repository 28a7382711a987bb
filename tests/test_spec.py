"""Task files: bad input gets one clear line and a non-zero exit, never a traceback."""

from __future__ import annotations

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
