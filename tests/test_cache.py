"""The analysis cache (issue 12, item 2): hits give the same plan, bad entries are rebuilt, cheap checks first."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from conftest import ROOT
from pfplan import cache
from pfplan.cache import analyse_cached, cache_dir, cache_key
from pfplan.cli import main
from pfplan.pipeline import solve
from pfplan.plan_io import dumps, plan_document
from pfplan.spec import load_task

CORNER = ROOT / "tasks" / "block_corner_2d.yaml"


@pytest.fixture
def own_cache(tmp_path, monkeypatch):
    d = tmp_path / "cache"
    monkeypatch.setenv("PFPLAN_CACHE", str(d))
    return d


def _plan_bytes(an) -> str:
    return dumps(plan_document(an, solve(an)))


def test_tests_do_not_write_the_users_cache():
    assert cache_dir() != Path.home() / ".cache" / "pfplan"
    assert os.environ["PFPLAN_CACHE"] == str(cache_dir())


def test_a_hit_gives_the_same_plan_bytes_even_from_another_path(tmp_path, own_cache):
    fresh, note = analyse_cached(load_task(CORNER))
    assert note.status == "miss" and note.path.parent == own_cache
    copy = tmp_path / "elsewhere.yaml"
    copy.write_bytes(CORNER.read_bytes())
    task = load_task(copy)
    hit, note2 = analyse_cached(task)
    assert note2.status == "hit" and "cache_load" in hit.timings
    assert hit.task is task and hit.partition.task is task  # the caller's task, not a pickled copy
    from pfplan.pipeline import analyse

    assert _plan_bytes(hit) == _plan_bytes(analyse(task))  # task_file names the copy in both
    assert _plan_bytes(fresh) == _plan_bytes(analyse(load_task(CORNER)))


def test_the_key_follows_the_task_bytes_the_resolution_and_the_code(tmp_path, monkeypatch):
    task = load_task(CORNER)
    k = cache_key(task, None)
    assert k == cache_key(task, task.planning.resolution)
    assert k != cache_key(task, 0.125)
    edited = tmp_path / "t.yaml"
    edited.write_bytes(CORNER.read_bytes() + b"\n# a comment changes the bytes\n")
    assert cache_key(load_task(edited), None) != k
    monkeypatch.setattr(cache, "code_version", lambda: "another version of the planner")
    assert cache_key(task, None) != k


def test_the_code_in_the_key_is_the_import_closure_of_the_pipeline(tmp_path):
    """Imports at the top, inside functions, of a module through its package, and a package's
    ``__init__``; a module nothing imports is left out."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    files = {
        "__init__.py": "",
        "pipeline.py": "import os\nfrom pkg.a import f\n\ndef g():\n    from pkg.sub.b import h\n",
        "a.py": "from pkg import d\n",
        "d.py": "import pkg.e\n",
        "e.py": "",
        "sub/__init__.py": "",
        "sub/b.py": "",
        "unused.py": "import pkg.pipeline\n",
    }
    for name, text in files.items():
        (pkg / name).write_text(text)
    got = {str(f.relative_to(pkg)) for f in cache.analysis_modules(pkg, "pipeline")}
    assert got == set(files) - {"unused.py"}


def test_every_class_an_analysis_pickles_is_in_the_key_and_the_executor_is_not():
    """A change to a class the cached analysis holds must invalidate the entry; a change to the
    run-time code (executor, turn guard, command line) need not."""
    import pickletools

    from pfplan.pipeline import analyse

    task = load_task(CORNER)
    data = cache.pickle_without_scene(analyse(task), task)
    names, modules = [], set()
    for op, arg, _ in pickletools.genops(data):
        if isinstance(arg, str):
            names.append(arg)
        if op.name == "STACK_GLOBAL" and len(names) >= 2 and names[-2].startswith("pfplan."):
            modules.add(names[-2])
    assert "pfplan.pfstates" in modules  # the test sees the analysis's classes
    hashed = {".".join(f.relative_to(cache._PACKAGE.parent).with_suffix("").parts) for f in cache.analysis_modules()}
    hashed |= {m.removesuffix(".__init__") for m in hashed}
    assert modules <= hashed
    assert not {"pfplan.executor", "pfplan.turn_guard", "pfplan.cli", "pfplan.plan_io"} & hashed


@pytest.mark.parametrize("damage", ["truncate", "garbage", "other key", "flip a byte"])
def test_a_corrupt_or_stale_entry_is_detected_and_rebuilt(own_cache, damage):
    task = load_task(CORNER)
    an, note = analyse_cached(task)
    data = note.path.read_bytes()
    if damage == "truncate":
        note.path.write_bytes(data[: len(data) // 2])
    elif damage == "garbage":
        note.path.write_bytes(b"\x00not a cache entry at all")
    elif damage == "other key":
        head, _, rest = data.partition(b"\n")
        f, key, digest = head.split(b" ")
        note.path.write_bytes(b" ".join([f, b"0" * len(key), digest]) + b"\n" + rest)
    else:
        mid = len(data) // 2
        note.path.write_bytes(data[:mid] + bytes([data[mid] ^ 0xFF]) + data[mid + 1:])
    again, note2 = analyse_cached(task)
    assert note2.status == "rebuilt" and note2.reason
    assert _plan_bytes(again) == _plan_bytes(an)
    assert analyse_cached(task)[1].status == "hit"


def test_no_cache_neither_reads_nor_writes(own_cache, capsys):
    assert main(["plan", str(CORNER), "--no-cache", "--quiet"]) == 0
    assert not own_cache.exists() or not any(own_cache.iterdir())
    assert main(["plan", str(CORNER), "--quiet"]) == 0
    assert len(list(own_cache.iterdir())) == 1


def _no_analysis(*args, **kwargs):
    raise AssertionError("the analysis was run")


def test_plan_view_and_simulate_reuse_the_analysis(tmp_path, own_cache, monkeypatch, capsys):
    plan = tmp_path / "p.json"
    assert main(["plan", str(CORNER), "-o", str(plan), "--quiet"]) == 0
    first = plan.read_bytes()
    import pfplan.pipeline

    monkeypatch.setattr(pfplan.pipeline, "analyse", _no_analysis)
    assert main(["plan", str(CORNER), "-o", str(plan), "--quiet"]) == 0
    assert plan.read_bytes() == first
    assert "read from the cache" in capsys.readouterr().out
    pytest.importorskip("pydrake")
    assert main(["view", str(CORNER), "--html", str(tmp_path / "v.html"), "--quiet"]) == 0
    assert main(["simulate", str(CORNER), "--plan", str(plan), "--trials", "1", "--quiet"]) == 0
    assert main(["compare", str(CORNER), "--plan", str(plan), "--modes", "hybrid", "--trials", "1",
                 "--quiet"]) == 0


def test_refusals_come_before_the_analysis(tmp_path, own_cache, monkeypatch, capsys):
    import pfplan.pipeline

    monkeypatch.setattr(pfplan.pipeline, "analyse", _no_analysis)
    notes = tmp_path / "notes.json"
    notes.write_text("{}")
    assert main(["plan", str(CORNER), "-o", str(notes)]) == 2
    bad_plan = tmp_path / "bad.json"
    bad_plan.write_text('{"format": "pfplan.plan/1", "task": "peg-hole-2d"}')
    pytest.importorskip("pydrake")
    for verb in ("simulate", "compare"):
        assert main([verb, str(CORNER), "--plan", str(bad_plan)]) == 2
        assert "is a plan for task 'peg-hole-2d'" in capsys.readouterr().err
    assert main(["simulate", str(CORNER), "--trials", "2", "--record", str(tmp_path / "r.html"),
                 "--record-trial", "2"]) == 2
    assert "--record-trial" in capsys.readouterr().err


def test_the_cache_keeps_the_most_recent_entries_within_its_limits(tmp_path):
    import time

    from pfplan.cache import prune

    paths = []
    for k in range(6):
        p = tmp_path / f"{k}.pickle"
        p.write_bytes(b"x" * 100)
        t = time.time() - 1000 + k * 10  # entry 5 is the newest
        os.utime(p, (t, t))
        paths.append(p)
    gone = prune(tmp_path, keep=paths[0], max_entries=3)
    assert sorted(p.name for p in gone) == ["1.pickle", "2.pickle"]  # 0 is kept though oldest
    assert sorted(p.name for p in tmp_path.iterdir()) == ["0.pickle", "3.pickle", "4.pickle", "5.pickle"]
    gone = prune(tmp_path, max_bytes=250)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["4.pickle", "5.pickle"]


def test_a_plan_made_at_another_resolution_is_executed_on_its_own_partition(tmp_path, own_cache, monkeypatch,
                                                                            capsys):
    pytest.importorskip("pydrake")
    plan = tmp_path / "fine.json"
    assert main(["plan", str(CORNER), "--resolution", "0.125", "-o", str(plan), "--quiet"]) == 0
    import pfplan.pipeline

    monkeypatch.setattr(pfplan.pipeline, "analyse", _no_analysis)  # only the 0.125 analysis is cached
    assert main(["simulate", str(CORNER), "--plan", str(plan), "--trials", "1", "--quiet"]) == 0
