"""Outputs (issue 12, item 1): never onto an input, replaced only when of the kind written, written atomically."""

from __future__ import annotations

import json
import os

import pytest

from conftest import ROOT
from pfplan.cli import main
from pfplan.errors import PlanFileError
from pfplan.outputs import atomic_write, guard_output, is_kind

CORNER = str(ROOT / "tasks" / "block_corner_2d.yaml")
PNG = b"\x89PNG\r\n\x1a\n" + b"\0" * 32


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("plan") / "p.json"
    assert main(["plan", CORNER, "-o", str(p), "--quiet"]) == 0
    return p


def _copy(src, dst):
    dst.write_bytes(src.read_bytes())
    return dst


def test_simulate_refuses_to_write_its_results_over_the_plan_it_reads(tmp_path, plan_file, capsys):
    pytest.importorskip("pydrake")
    p = _copy(plan_file, tmp_path / "p.json")
    before = p.read_bytes()
    for spelling in (str(p), str(tmp_path / "sub" / ".." / "p.json")):
        (tmp_path / "sub").mkdir(exist_ok=True)
        assert main(["simulate", CORNER, "--plan", str(p), "--json", spelling]) == 2
        assert "is also an input" in capsys.readouterr().err
    link = tmp_path / "link.json"
    link.symlink_to(p)
    assert main(["simulate", CORNER, "--plan", str(p), "--json", str(link), "--force"]) == 2
    assert p.read_bytes() == before


def test_results_never_replace_a_plan_or_a_users_file(tmp_path, plan_file, capsys):
    pytest.importorskip("pydrake")
    p = _copy(plan_file, tmp_path / "other_plan.json")
    mine = tmp_path / "mine.json"
    mine.write_text('{"notes": 1}')
    for verb in ("simulate", "compare"):
        for target in (p, mine):
            before = target.read_bytes()
            assert main([verb, CORNER, "--json", str(target)]) == 2
            assert "refusing to overwrite" in capsys.readouterr().err
            assert target.read_bytes() == before


def test_a_figure_replaces_only_a_png_by_content_or_with_force(tmp_path, capsys):
    fake = tmp_path / "fig.png"
    fake.write_text("my thesis, saved with the wrong name")
    assert main(["plan", CORNER, "--figure", str(fake), "--quiet"]) == 2
    assert fake.read_text().startswith("my thesis")
    real = tmp_path / "real.png"
    real.write_bytes(PNG)
    assert main(["plan", CORNER, "--figure", str(real), "--quiet"]) == 0
    assert real.read_bytes()[:8] == PNG[:8] and real.stat().st_size > 10_000
    assert main(["plan", CORNER, "--figure", str(fake), "--force", "--quiet"]) == 0
    assert fake.read_bytes()[:8] == PNG[:8]


def test_the_plan_file_is_recognised_by_content_not_extension(tmp_path, capsys):
    odd = tmp_path / "plan.txt"
    assert main(["plan", CORNER, "-o", str(odd), "--quiet"]) == 0  # a new file: any name
    assert main(["plan", CORNER, "-o", str(odd), "--quiet"]) == 0  # a plan: replaced
    notes = tmp_path / "notes.json"
    notes.write_text(json.dumps({"format": "something else"}))
    assert main(["plan", CORNER, "-o", str(notes), "--quiet"]) == 2
    assert json.loads(notes.read_text()) == {"format": "something else"}


def test_the_task_file_is_never_an_output_even_with_force(tmp_path, capsys):
    task = _copy(ROOT / "tasks" / "block_corner_2d.yaml", tmp_path / "t.yaml")
    before = task.read_bytes()
    for flag in ("-o", "--figure"):
        assert main(["plan", str(task), flag, str(task), "--force"]) == 2
        assert task.read_bytes() == before


def test_kinds_by_content(tmp_path):
    f = tmp_path / "x"
    f.write_bytes(PNG)
    assert is_kind(f, "png") and not is_kind(f, "html") and not is_kind(f, "plan")
    f.write_text("<!DOCTYPE html>\n<html><head><title>Drake MeshCat</title>")
    assert is_kind(f, "html") and not is_kind(f, "png")
    f.write_text("<html><body>my page</body></html>")
    assert not is_kind(f, "html")
    f.write_text(json.dumps({"task": "t", "mode": "damping", "trials": 1, "successes": 1, "runs": []}))
    assert is_kind(f, "results") and not is_kind(f, "plan")
    f.write_text(json.dumps([{"format": "pfplan.results/1"}]))
    assert is_kind(f, "results")
    with pytest.raises(PlanFileError, match="folder"):
        guard_output(tmp_path / "missing" / "x.png", "png", "--figure")


def test_an_interrupted_write_leaves_the_old_file_and_no_litter(tmp_path, monkeypatch):
    target = tmp_path / "p.json"
    target.write_text("old")
    os.chmod(target, 0o640)

    def boom(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(KeyboardInterrupt):
        atomic_write(target, "new")
    assert target.read_text() == "old" and os.listdir(tmp_path) == ["p.json"]
    monkeypatch.undo()
    atomic_write(target, "new")
    assert target.read_text() == "new" and os.listdir(tmp_path) == ["p.json"]
    assert target.stat().st_mode & 0o777 == 0o640
