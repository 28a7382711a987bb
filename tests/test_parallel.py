"""pfplan compare gives the same document in one process, in two, and on a local Dask cluster."""

from __future__ import annotations

import json
import sys

import pytest

from conftest import ROOT
from pfplan.cli import main

pytest.importorskip("pydrake")

PEG = str(ROOT / "tasks" / "peg_hole_2d.yaml")
ARGS = ["compare", PEG, "--modes", "hybrid,position,spiral", "--trials", "2", "--seed", "4", "--quiet"]


def _run(tmp_path, name, *extra):
    out = tmp_path / f"{name}.json"
    assert main([*ARGS, "--json", str(out), *extra]) == 0
    return json.loads(out.read_text())


@pytest.fixture(scope="module")
def one(tmp_path_factory):
    """The document of the run in one process."""
    return _run(tmp_path_factory.mktemp("one"), "one", "--jobs", "1")


def test_one_process_and_two_give_the_same_document(tmp_path, one):
    two = _run(tmp_path, "two", "--jobs", "2")
    assert one == two
    assert [r["mode"] for r in one["rows"]] == ["hybrid", "position", "spiral"] and len(one["pairs"]) == 3


@pytest.mark.skipif(sys.version_info < (3, 11), reason="workers are replaced on Python 3.11 and later")
def test_workers_replaced_after_every_trial_give_the_same_document(tmp_path, one, monkeypatch):
    """Each worker runs one trial and is replaced (TRIALS_PER_WORKER = 1): a fresh process reads the
    campaign again, and the document is the one-process one."""
    import models.parallel

    monkeypatch.setattr(models.parallel, "TRIALS_PER_WORKER", 1)
    assert _run(tmp_path, "replaced", "--jobs", "2") == one


def test_a_local_dask_cluster_gives_the_same_document(tmp_path, one):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        dask = _run(tmp_path, "dask", "--scheduler", cluster.scheduler_address)
    assert dask == one


def test_an_unreachable_scheduler_is_a_one_line_error(capsys):
    pytest.importorskip("distributed")
    code = main([*ARGS, "--scheduler", "tcp://127.0.0.1:9"])
    err = capsys.readouterr().err
    assert code == 2 and "--scheduler" in err and len(err.strip().splitlines()) == 1
