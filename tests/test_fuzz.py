"""Fuzzing (issue 12, item 9): any YAML document is a valid task or a one-line error; any plan file
is usable or a one-line error. Never a traceback. A bounded run here; ``make test-all`` runs more."""

from __future__ import annotations

import copy
import json
import math

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import ROOT
from pfplan.errors import PfplanError, PlanFileError, TaskError
from pfplan.spec import Task, load_task, parse_yaml, task_from_dict

CORNER = ROOT / "tasks" / "block_corner_2d.yaml"
BASE = yaml.safe_load(CORNER.read_text())
FEW = settings(max_examples=60, deadline=None, derandomize=True,
               suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
MANY = settings(max_examples=1500, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
                    st.sampled_from(["x", "y", "z", "rx", "box", "convex", "mesh", "floor", "wall", "3e-3", ".5"]))
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                       st.dictionaries(st.text(max_size=6), inner, max_size=3)),
                      max_leaves=8)


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, prefix + (i,))


PATHS = [p for p in _paths(BASE) if p]


@st.composite
def mutated_tasks(draw):
    d = copy.deepcopy(BASE)
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(PATHS))
        node = d
        try:
            for k in path[:-1]:
                node = node[k]
            action = draw(st.sampled_from(["replace", "delete", "add"]))
            if action == "delete":
                del node[path[-1]]
            elif action == "add" and isinstance(node, dict):
                node[draw(st.text(min_size=1, max_size=8))] = draw(values)
            else:
                node[path[-1]] = draw(values)
        except (KeyError, IndexError, TypeError):
            pass
    return d


def _one_line(exc: PfplanError) -> None:
    text = str(exc)
    assert text and "\n" not in text and "Traceback" not in text, text


def _check_task_dict(d) -> None:
    try:
        task = task_from_dict(d, source=None)
    except TaskError as exc:
        _one_line(exc)
        return
    assert isinstance(task, Task)
    assert all(math.isfinite(v) for v in task.uncertainty.position)


@FEW
@given(mutated_tasks())
def test_mutated_task_documents_are_valid_or_one_line_errors(d):
    _check_task_dict(d)


@FEW
@given(st.text(alphabet=st.sampled_from(list("abc:-[]{}#&*!|>'\"%@`,.0123456789eE \n\t")), max_size=120))
def test_any_text_is_a_yaml_error_or_a_schema_error(text):
    try:
        data = parse_yaml(text)
    except TaskError as exc:
        _one_line(exc)
        return
    if isinstance(data, dict):
        _check_task_dict(data)


@st.composite
def edited_task_text(draw):
    text = CORNER.read_text()
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(text)))
        op = draw(st.sampled_from(["delete", "insert", "duplicate line"]))
        if op == "delete":
            text = text[:i] + text[i + draw(st.integers(1, 12)):]
        elif op == "insert":
            text = text[:i] + draw(st.text(alphabet=st.sampled_from(list(":-[]{},#&*!|> .e3\n\t'\"")), max_size=4)) \
                + text[i:]
        else:
            lines = text.splitlines(keepends=True)
            k = draw(st.integers(0, len(lines) - 1))
            text = "".join(lines[:k + 1] + lines[k:])
    return text


@FEW
@given(edited_task_text())
def test_edited_task_files_load_or_fail_in_one_line(tmp_path_factory, text):
    p = tmp_path_factory.mktemp("fuzz") / "t.yaml"
    p.write_text(text)
    try:
        load_task(p)
    except TaskError as exc:
        _one_line(exc)


# ------------------------------------------------------------------ plan files

pytest.importorskip("pydrake")


@pytest.fixture(scope="module")
def plan_setup(tmp_path_factory):
    from conftest import analysis
    from pfplan.pipeline import solve
    from pfplan.plan_io import plan_document

    an = analysis(str(CORNER))
    doc = json.loads(json.dumps(plan_document(an, solve(an))))
    return an, doc, tmp_path_factory.mktemp("plans")


@st.composite
def mutated_plans(draw, doc):
    d = copy.deepcopy(doc)
    paths = [p for p in _paths(d) if p]
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(paths))
        node = d
        try:
            for k in path[:-1]:
                node = node[k]
            if draw(st.booleans()):
                del node[path[-1]]
            else:
                node[path[-1]] = draw(values)
        except (KeyError, IndexError, TypeError):
            pass
    return d


def _check_plan(an, d, folder) -> None:
    from models.runner import operators_for
    from pfplan.plan_io import read_plan

    p = folder / "p.json"
    p.write_text(json.dumps(d) if not isinstance(d, str) else d)
    try:
        ops = operators_for(an, read_plan(str(p), an.task), str(p))
    except PlanFileError as exc:
        _one_line(exc)
        return
    from pfplan.executor import Executor

    Executor(an, ops.copy(), "damping")  # what a trial builds from it


@FEW
@given(st.data())
def test_mutated_plan_files_are_usable_or_one_line_errors(plan_setup, data):
    an, doc, folder = plan_setup
    _check_plan(an, data.draw(mutated_plans(doc)), folder)


@FEW
@given(st.text(max_size=60))
def test_any_text_as_a_plan_file_is_a_one_line_error(plan_setup, text):
    an, doc, folder = plan_setup
    _check_plan(an, text, folder)


@pytest.mark.slow
@MANY
@given(mutated_tasks())
def test_many_mutated_task_documents(d):
    _check_task_dict(d)


@pytest.mark.slow
@MANY
@given(st.data())
def test_many_mutated_plan_files(plan_setup, data):
    an, doc, folder = plan_setup
    _check_plan(an, data.draw(mutated_plans(doc)), folder)
