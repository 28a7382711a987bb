"""Shared task catalogue: the shipped tasks, the reference partition, and degenerate ones."""

from __future__ import annotations

import functools
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
TASKS = sorted((ROOT / "tasks").glob("*.yaml"))
REFERENCE = SHARED / "reference" / "partitions"


@functools.lru_cache(maxsize=None)
def analysis(path: str, resolution: float | None = None):
    """Analyse a task once per test session (the planner is deterministic)."""
    from pfplan.pipeline import analyse
    from pfplan.spec import load_task

    return analyse(load_task(path), resolution)


def _rotates(path: Path) -> bool:
    import yaml

    return any(d.startswith("r") for d in yaml.safe_load(path.read_text())["dofs"])


#: the shipped tasks; those with a rotational dof take minutes to analyse and run with ``-m slow``
SHIPPED = [pytest.param(p.name, marks=pytest.mark.slow) if _rotates(p) else p.name for p in TASKS]


@pytest.fixture(params=SHIPPED)
def shipped(request):
    """The analysis of each shipped task."""
    return analysis(str(ROOT / "tasks" / request.param))


@pytest.fixture
def corner():
    return analysis(str(ROOT / "tasks" / "block_corner_2d.yaml"))


@pytest.fixture(autouse=True, scope="session")
def _analysis_cache_in_a_temporary_folder(tmp_path_factory):
    """Tests never write the user's analysis cache (~/.cache/pfplan): PFPLAN_CACHE points elsewhere."""
    import os

    old = os.environ.get("PFPLAN_CACHE")
    os.environ["PFPLAN_CACHE"] = str(tmp_path_factory.mktemp("pfplan-cache"))
    yield
    if old is None:
        os.environ.pop("PFPLAN_CACHE", None)
    else:
        os.environ["PFPLAN_CACHE"] = old
