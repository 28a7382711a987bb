"""Shared task catalogue: the shipped tasks, the reference partition, and degenerate ones; the hypothesis profile.

Property tests draw the same examples on every run (``derandomize``: `make test` and CI give the same verdict on the
same code); ``PFPLAN_HYPOTHESIS=explore`` draws afresh each run, to search for new counterexamples (a failure found
that way goes into the tests as an explicit example).
"""

from __future__ import annotations

import dataclasses
import functools
import os
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import settings

from pfplan.dofs import ROTATIONAL

settings.register_profile("fixed", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("PFPLAN_HYPOTHESIS", "fixed"))

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
#: every shipped task file
ALL_TASKS = sorted((ROOT / "tasks").glob("*.yaml"))


def _dofs(path: Path) -> list:
    return yaml.safe_load(path.read_text())["dofs"]


#: the shipped tasks the dense planner analyses (up to 3 dofs); the 6-dof ones wait for issue 9's
#: on-demand method (`pfplan plan` refuses them with exit 4, tests/test_six_dof.py)
TASKS = [p for p in ALL_TASKS if len(_dofs(p)) <= 3]
#: the shipped tasks with more dofs than the dense planner takes
HIGH_DOF_TASKS = [p for p in ALL_TASKS if len(_dofs(p)) > 3]
#: shipped tasks whose analysis takes minutes: their parametrised tests run with ``-m slow``
#: (the mesh task, and every task with a rotational dof)
SLOW_TASKS = {"mesh_peg_hole.yaml"}


def rotates(path: Path) -> bool:
    """Whether a task file has a rotational dof."""
    return bool(ROTATIONAL & set(_dofs(path)))


def _slow(path: Path) -> bool:
    return path.name in SLOW_TASKS or rotates(path)


def task_params(paths=TASKS) -> list:
    """The shipped task names as pytest parameters, the slow ones marked ``slow``."""
    return [pytest.param(p.name, marks=pytest.mark.slow) if _slow(p) else p.name for p in paths]
REFERENCE = SHARED / "reference" / "partitions"


@functools.lru_cache(maxsize=None)
def analysis(path: str, resolution: float | None = None):
    """Analyse a task once per test session (the planner is deterministic)."""
    from pfplan.pipeline import analyse
    from pfplan.spec import load_task

    return analyse(load_task(path), resolution)


@pytest.fixture(params=task_params())
def shipped(request):
    """The analysis of each shipped task."""
    return analysis(str(ROOT / "tasks" / request.param))


@pytest.fixture
def corner():
    return analysis(str(ROOT / "tasks" / "block_corner_2d.yaml"))


def executor_on(an, mode: str = "hybrid", **control):
    """An executor of ``an``'s plan in ``mode``, the task's ``control`` settings replaced by ``control``."""
    from pfplan.executor import Executor
    from pfplan.pipeline import solve
    from pfplan.run_operators import Operators

    if control:
        an = dataclasses.replace(an, task=dataclasses.replace(an.task, control=dataclasses.replace(an.task.control,
                                                                                                   **control)))
    return Executor(an, Operators.from_solution(an, solve(an)), mode)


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


def on_demand(task):
    """``task`` planned by the on-demand method (DESIGN.md §11)."""
    return dataclasses.replace(task, planning=dataclasses.replace(task.planning, method="on-demand"))


def state_signature(an, names=None):
    """The CGraph of an analysis as a networkx graph whose nodes carry what a state is (null or force,
    goal or not, its hypotheses), for isomorphism up to renaming; ``names`` keeps only those states."""
    import networkx as nx

    part = an.partition
    g = nx.Graph()
    for s in part.states:
        if names is None or s.name in names:
            g.add_node(s.name, null=s.null_force, goal=s.goal, hyps=tuple(sorted(part.hypothesis_names(s))))
    g.add_edges_from((a, b) for a, b in an.cgraph.edges() if a in g and b in g)
    return g


def small_cube():
    """tasks/cube_corner_6dof.yaml reduced: a 16 mm workspace and +-0.03 rad turns (216 cells of 2 U)."""
    from pfplan.spec import task_from_dict

    doc = yaml.safe_load((ROOT / "tasks" / "cube_corner_6dof.yaml").read_text())
    doc["workspace"] = {"x": [-0.005, 0.011], "y": [-0.005, 0.011], "z": [-0.005, 0.011],
                        "rx": [-0.03, 0.03], "ry": [-0.03, 0.03], "rz": [-0.03, 0.03]}
    doc["start"] = {"configuration": [0.008, 0.008, 0.008, 0.0, 0.0, 0.0],
                    "spread": [0.001, 0.001, 0.001, 0.005, 0.005, 0.005]}
    return task_from_dict(doc)


@pytest.fixture(scope="session")
def peg_6dof_cells():
    """The shipped six-dof peg: its task, FCL scene, and the origin and cell of its measurement grid at 2 U."""
    from pfplan.fcl_scene import Scene
    from pfplan.partition_build import measurement_grid
    from pfplan.spec import load_task

    task = load_task(ROOT / "tasks" / "peg_hole_6dof.yaml")
    origin, cell, _ = measurement_grid(task, 2.0)
    return task, Scene.from_task(task), origin, cell


@pytest.fixture(scope="session")
def reduced_cube_plan():
    """``(analysis, solution)`` of :func:`small_cube`, made once per session for the six-dof tests (read only;
    tests that change it do so through ``monkeypatch``)."""
    from pfplan.pipeline import analyse, solve

    an = analyse(small_cube())
    return an, solve(an)


#: the shipped six-dof tasks (by file stem)
SIX_DOF_TASKS = ("peg_hole_6dof", "cube_corner_6dof")


@functools.lru_cache(maxsize=None)
def six_dof_parts(name: str):
    """The moving part's polytope and the environment parts' (part, polytope) of a shipped six-dof task."""
    from pfplan.fcl_scene import Scene
    from pfplan.features import MOVING
    from pfplan.spec import load_task

    task = load_task(ROOT / "tasks" / f"{name}.yaml")
    scene = Scene.from_task(task)
    return scene.polytope(MOVING), [(p, scene.polytope(p)) for p in range(len(task.environment))]

def same(a: np.ndarray, b: np.ndarray) -> bool:
    """The same shape, dtype and bytes (signed zeros included)."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()
