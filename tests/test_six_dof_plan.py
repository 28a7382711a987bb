"""Six-dof plans by the on-demand method (pfplan/on_demand/six_dof.py; DESIGN.md §3, §11; issue 9).

Default run: a reduced cube-in-a-corner (tasks/cube_corner_6dof.yaml with a 16 mm workspace and
±0.03 rad turns: 216 cells of 2 U) plans soundly; its goal states touch all three walls; a cube resting
tilted on the floor, measured within U (0.5 U in translation: the slices' approximation), is labelled with the floor hypothesis, and its true
reaction force (one corner's generalized normal) classifies to a force state that holds it. Slow: the
shipped cube task plans soundly from the CLI. The executor's run-time labels and cones equal the slow
paths. The reduced cube's plan is tests/conftest.py's ``reduced_cube_plan``; the run-time commands on it
(turn guard, goal press, hybrid specs) are tested in tests/test_six_dof_runtime.py.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pfplan import cli
from pfplan.kinematics import pose_from_q
from pfplan.pipeline import analyse, solve
from pfplan.solution import soundness
from pfplan.spec import load_task

ROOT = Path(__file__).resolve().parents[1]
CUBE = ROOT / "tasks" / "cube_corner_6dof.yaml"


@pytest.fixture
def planned(reduced_cube_plan):
    return reduced_cube_plan


def test_the_reduced_cube_plans_soundly_on_demand(planned):
    an, sol = planned
    assert an.method == "on-demand"
    assert soundness(an.space, sol) == []
    goals = an.space.goal_states()
    assert goals and goals <= set(sol.states)
    cs = an.cs
    for g in goals:  # a goal state: every hypothesis touches the three walls
        assert all({"floor", "wall", "back"} <= cs.hypotheses[h].parts for h in an.space.state(g).hypotheses)
    assert len(an.partition.sps) > 1 and an.explored["hypotheses"] <= 7


@pytest.mark.slow
def test_an_unchamfered_hole_one_cell_across_plans_soundly():
    """square-peg-005 of the six-dof family (seed 1): an 11.94 mm peg into a 12.11 mm unchamfered hole 9.2 mm deep
    under U = 0.51 mm. Refused with two shared faces asked everywhere (no goal state in the start's component)."""
    from pfplan.six_dof_families import family
    from pfplan.spec import task_from_dict

    doc = dict(family(1, 6)[5])
    task = task_from_dict(doc)
    an = analyse(task)
    sol = solve(an)
    assert an.frontiers.min_faces == 1
    assert soundness(an.space, sol) == [] and set(sol.goals)


def _resting_on_floor(tilt: tuple) -> np.ndarray:
    """A cube configuration tilted by ``tilt`` (rx, ry, rz) with its lowest corner on the floor (y = 0), 8 mm
    from the other walls."""
    q = np.array([0.008, 0.0, 0.008, *tilt])
    corners = np.array([[x, y, z] for x in (0, 0.04) for y in (0, 0.04) for z in (0, 0.04)])
    X = pose_from_q(("x", "y", "z", "rx", "ry", "rz"), q)
    world = corners @ X[:3, :3].T + X[:3, 3]
    q[1] -= world[:, 1].min()
    return q


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.tuples(*[st.floats(-0.02, 0.02)] * 3), st.tuples(*[st.floats(-0.5, 0.5)] * 3 + [st.floats(-1.0, 1.0)] * 3))
def test_a_true_floor_contact_measured_within_U_is_labelled_and_classified_with_the_floor(planned, tilt, error):
    """The translation errors stay within 0.5 U: the labels are decided on the rotation lattice's slices
    (U apart here), the method's one approximation (pfplan/on_demand/rotation_slices.py). A box's nearest
    slice lies up to U from the true turn about each axis (U/2 for a grid cell's own box), and a corner
    40 mm from the frame then moves in height by up to 40 mm x 2 x 0.0175 rad = 1.4 mm = 0.47 U; at 0.94 U
    a tilt-free cube on the floor was missed."""
    an, _ = planned
    cs = an.cs
    q = _resting_on_floor(tilt)
    assert not cs.oracle.colliding_many(q[None] + np.r_[0, 1e-7, 0, 0, 0, 0])[0]
    q_hat = q + np.asarray(error) * cs.U
    floor = [h for h, hyp in enumerate(cs.hypotheses) if hyp.parts == frozenset({"floor"})]
    assert len(floor) == 1
    label = int(cs.labels(q_hat[None])[0])
    assert label >> floor[0] & 1, (q_hat, cs.hypotheses_of(label))
    # the reaction of the corner that touches: its generalized normal at q, 10 N
    rows = cs.hypotheses[floor[0]].normals_at(q)
    corners = cs.hypotheses[floor[0]].contacts
    g = np.array([c.g(q) for c in corners])
    f = 10.0 * rows[int(np.argmin(np.abs(g)))]
    state = an.space.classify(q_hat, f)
    assert state is not None and not state.null_force
    assert floor[0] in state.hypotheses, (state.name, [cs.hypotheses[h].name for h in state.hypotheses])


def _witnesses(cs, part, sp: int, h: int) -> np.ndarray:
    """(k, 6) configurations of merged hypothesis ``h`` in the boxes of SP ``sp``'s cells: one per cell and
    feature-pair hypothesis merged into ``h`` that the cell's label holds (:meth:`RotationSlices.witness`)."""
    out = []
    for q_hat in part.sp_cells(sp):
        k = tuple(np.round((q_hat - cs.origin) / cs.cell).astype(int))
        for p in cs.pair_labels[int(cs.pair_grid[k])] if cs.pair_grid[k] > 0 else ():
            if int(p) in cs.rows_of_pair[h]:
                w = cs.slices.witness(q_hat, int(p))
                if w is not None:
                    out.append(w)
    return np.array(out).reshape(-1, 6)


def test_a_goal_region_in_six_dofs_holds_every_configuration_its_hypotheses_allow(planned):
    """pfplan/on_demand/six_dof_goals.py on the reduced cube, its goal the three walls plus a region on x (the
    wall's normal). An unbounded region changes no goal; with ``x <= hi``, a force state is a goal only when
    every witness configuration of its hypotheses (one per cell and merged feature-pair hypothesis, found in
    the cells' boxes by the slices, not by the rule) has ``x <= hi``, and one with a witness past ``hi`` is
    not; a wider region loses no goal."""
    from dataclasses import replace

    from pfplan.on_demand.six_dof_goals import six_dof_goal_rule
    from pfplan.spec import Goal

    an, _ = planned
    cs, part, task = an.cs, an.partition, an.task
    force = [s for s in part.states if not s.null_force]

    def rule(hi: float):
        region = ((-np.inf, hi),) + ((-np.inf, np.inf),) * 5
        t = replace(task, goal=Goal(contacts=task.goal.contacts, region=region))
        return six_dof_goal_rule(t, cs, part.sp_grid, part.origin, part.cell)

    unbounded = rule(np.inf)
    assert [unbounded(s.sp, s.hypotheses) for s in force] == [s.goal for s in force]
    goals = [s for s in force if s.goal]
    assert goals
    x_max = {s.name: max(float(_witnesses(cs, part, s.sp, h)[:, 0].max()) for h in s.hypotheses) for s in goals}
    values = sorted(set(x_max.values()))
    # a bound below some state's witness (the middle of the values met, or below them all when they are one)
    hi = 0.5 * (values[0] + values[-1]) if len(values) > 1 else values[0] - 1e-6
    tight, wide, roomy = rule(hi), rule(hi + 0.002), rule(1.0)
    rejected = 0
    for s in goals:
        ok = tight(s.sp, s.hypotheses)
        if x_max[s.name] > hi:
            assert not ok, s.name
            rejected += 1
        if ok:
            assert x_max[s.name] <= hi and wide(s.sp, s.hypotheses), s.name
        assert roomy(s.sp, s.hypotheses), s.name  # a finite region holding the whole workspace loses no goal
    assert rejected > 0
    for s in force:
        if not s.goal:
            assert not tight(s.sp, s.hypotheses) and not roomy(s.sp, s.hypotheses)


@pytest.mark.slow
def test_the_cube_in_the_corner_plans_soundly_from_the_cli(tmp_path, capsys):
    _plans_soundly_from_the_cli(CUBE, tmp_path, capsys)


def _plans_soundly_from_the_cli(path, tmp_path, capsys):
    """``pfplan plan`` writes a plan with states by the on-demand method, and the analysis of the same
    task has a sound solution: ``(analysis, solution)``."""
    out = tmp_path / "p.json"
    assert cli.main(["plan", str(path), "-o", str(out), "--no-cache"]) == 0
    assert "method: on-demand" in capsys.readouterr().out
    assert json.loads(out.read_text())["solution"]["states"]
    an = analyse(load_task(path))
    sol = solve(an)
    assert soundness(an.space, sol) == []
    return an, sol


def test_the_reduced_cube_draws_no_workspace_warning(planned):
    """Six-dof surfaces have no samples and a merged hypothesis one witness configuration, so
    ``goal_near_workspace`` has nothing to measure: it says nothing (it took numpy's mean of no samples,
    and warned of the witness's turn, printed as mm, against the workspace's rotation faces)."""
    import warnings

    from pfplan.diagnostics import goal_near_workspace

    an, _ = planned
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert goal_near_workspace(an) == []


def test_a_resolution_given_for_a_six_dof_task_is_refused_in_one_line(capsys):
    """The six-dof grid's cell is fixed; a --resolution would be ignored, so it is refused, naming the flag."""
    assert cli.main(["plan", str(CUBE), "--resolution", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("pfplan plan: error: --resolution: got 1;") and "2 U" in err[0], err


def test_a_six_dof_refusal_gets_no_resolution_hint_and_samples_no_dense_contact_space(planned, monkeypatch):
    """A refused six-dof plan is reported as refused: the resolution hint of fewer dofs samples a dense contact
    space at a finer cell (pfplan/diagnostics.py), which for square-peg-005 of the six-dof family (seed 1, an
    unchamfered hole) grew to 23 GB and had ``pfplan plan`` killed without a word. Fails with the hint tried."""
    import pfplan.contact_sampling
    from pfplan.diagnostics import explain_no_plan
    from pfplan.errors import NoPlanError

    def sampled(*args, **kwargs):
        raise AssertionError("a dense contact space sampled for a six-dof refusal")

    monkeypatch.setattr(pfplan.contact_sampling, "build_contact_space", sampled)
    an, _ = planned
    assert explain_no_plan(an, NoPlanError("no plan from initial state OO")) is None


@pytest.mark.slow
def test_the_peg_in_the_hole_plans_soundly_from_the_cli_with_its_goal_region(tmp_path, capsys):
    """tasks/peg_hole_6dof.yaml (goal: the floor touched, the tip at least 8 mm in): a sound plan whose goal
    states all touch the floor, with every configuration their hypotheses allow inside the region."""
    from pfplan.on_demand.six_dof_goals import region_allows

    an, sol = _plans_soundly_from_the_cli(ROOT / "tasks" / "peg_hole_6dof.yaml", tmp_path, capsys)
    cs, part = an.cs, an.partition
    region = np.asarray(an.task.goal.region)
    goals = [s for s in part.states if s.goal]
    assert goals and {g.name for g in goals} & set(sol.states)
    for g in goals:
        assert all("floor" in cs.hypotheses[h].parts for h in g.hypotheses)
        assert all(region_allows(cs, h, part.sp_cells(g.sp), region) for h in g.hypotheses)


def _labels_by_the_loop(cs, Q: np.ndarray) -> np.ndarray:
    """:meth:`SixDofContactSpace.labels` as it was first written: a loop over the slice hypotheses met, each
    merged by name at every call (the slow path of its per-hypothesis bits)."""
    from pfplan.on_demand.merged_labels import merged_contacts

    hit = cs.slices.labels(Q)
    out = np.zeros(len(Q), dtype=np.int64)
    for h in np.flatnonzero(hit.any(axis=0)):
        name = merged_contacts(cs.slices.keys[h], cs.merged.level, cs.slices.moving, cs.slices.env)
        j = cs._merged_index.get(name)
        if j is not None:
            out |= hit[:, h].astype(np.int64) << cs.index_of[j]
    free = ~cs.oracle.colliding_many(Q)
    return out | ((out != 0) | free).astype(np.int64)


def test_six_dof_labels_and_kept_answers_equal_the_slow_paths(planned):
    """The executor's run-time paths (issue 9): the labels with each slice hypothesis's bit found once, the
    last labels kept by configuration, and the normals kept by (hypothesis, configuration), against the
    computations they replaced, on measured poses around the SPs' cells (several of them in contact)."""
    from pfplan.on_demand.six_dof_space import LABELS_KEPT

    an, _ = planned
    cs, part = an.cs, an.partition
    rng = np.random.default_rng(3)
    cells = np.vstack([part.sp_cells(sp)[:4] for sp in range(len(part.sps))])
    Q = cells + rng.uniform(-0.5, 0.5, cells.shape) * part.cell
    labels = cs.labels(Q)
    assert labels.tolist() == _labels_by_the_loop(cs, Q).tolist()
    assert len({int(v) for v in labels}) > 2  # poses of several labels, contacts among them
    # a row's label does not depend on the rows asked with it (keep_labels asks many poses at once)
    assert [int(cs.labels(q[None])[0]) for q in Q] == labels.tolist()
    cs._labels_kept.clear()
    cs.keep_labels(Q[:40])
    assert [cs._labels_kept[q.tobytes()] for q in Q[:40]] == labels[:40].tolist()
    for q, expected in zip(np.vstack([Q, Q[::-1]]), np.concatenate([labels, labels[::-1]])):
        assert cs.label_margin(q) == (int(expected), 0.0)  # asked again, from the kept ones or afresh
    assert len(cs._labels_kept) <= LABELS_KEPT
    for sp in range(len(part.sps)):
        q_s = part.sp_configuration(sp)
        for h in part.sps[sp].hypotheses:
            if cs.hypotheses[h].is_free:
                continue
            first, again = cs.normals_near(h, q_s), cs.normals_near(h, q_s.copy())
            assert again is first and not first.flags.writeable
            fresh = np.stack([c.normal_at(q_s) for c in cs.hypotheses[h].contacts])
            assert first.tobytes() == fresh.tobytes()


def test_the_cones_kept_by_the_partition_are_those_the_identification_computed(planned):
    """The force states' cones the executor's identification reads (:meth:`SixDofPartition.cones`) are those
    the partition made its force regions of, kept at analysis time: equal, bit for bit, to
    :meth:`SixDofContactSpace.normals_over` over each SP's cells, as it computed them at every first visit."""
    an, _ = planned
    cs, part = an.cs, an.partition
    assert set(part.generators) == set(range(len(part.sps)))
    for sp in range(len(part.sps)):
        q = part.sp_cells(sp)
        fresh = {h: cs.normals_over(h, q, part.cell) for h in part.sps[sp].hypotheses if h != 0}
        cones = part.cones(sp)
        assert list(cones) == list(fresh)
        for h, g in fresh.items():
            assert cones[h].shape == g.shape and cones[h].tobytes() == g.tobytes()


def test_the_cones_with_the_corner_normals_kept_equal_those_computed_afresh(planned, monkeypatch):
    """:meth:`SixDofContactSpace.normals_over` keeps each contact's normal at each box corner by its surface
    (the hypotheses of an SP share both); its cones equal, bit for bit, those with every corner's normals
    computed afresh for each hypothesis (``normals_at`` of the hypothesis's held contacts, as before), and
    the reduced cube's hypotheses do share surfaces (else the memo is never asked twice)."""
    from pfplan.features import normals_at

    an, _ = planned
    cs, part = an.cs, an.partition
    shared = [(sp, h) for sp in range(len(part.sps)) for h in part.sps[sp].hypotheses if h != 0]
    kept = {(sp, h): cs.normals_over(h, part.sp_cells(sp), part.cell) for sp, h in shared}
    by_surface = {}
    for _, h in shared:
        for s in cs.hypotheses[h].surfaces:
            by_surface.setdefault(s, set()).add(h)
    assert any(len(hs) > 1 for hs in by_surface.values())
    monkeypatch.setattr(type(cs), "_normals_at_corner",
                        lambda self, h, rows, q: normals_at([self.hypotheses[h].contacts[r] for r in rows], q))
    for (sp, h), g in kept.items():
        fresh = cs.normals_over(h, part.sp_cells(sp), part.cell)
        assert fresh.shape == g.shape and fresh.tobytes() == g.tobytes()


def test_the_identification_with_labels_asked_at_once_names_the_states_it_named_pose_by_pose(planned, monkeypatch):
    """:func:`pfplan.identification.classify_reading` hands the poses it steps round an impossible reading to
    :meth:`SixDofContactSpace.keep_labels` first; without that (each pose labelled when classified) it must
    name the same state for every reading: poses off the SPs' cells, forces pressed and light."""
    from pfplan.identification import classify_reading

    an, _ = planned
    cs, part = an.cs, an.partition
    rng = np.random.default_rng(11)
    cells = np.vstack([part.sp_cells(sp)[:1] for sp in range(len(part.sps))])
    Q = cells + rng.uniform(-1.5, 1.5, cells.shape) * part.cell
    F = rng.standard_normal(Q.shape) * rng.choice([0.05, 5.0], size=(len(Q), 1))

    def names():
        cs._labels_kept.clear()
        return [getattr(classify_reading(an, q, f), "name", None) for q, f in zip(Q, F)]

    fast = names()
    monkeypatch.setattr(type(cs), "keep_labels", lambda self, poses: None)
    slow = names()
    assert fast == slow
    assert len(set(fast) - {None}) >= 2 and None in fast, fast  # states, and readings no state holds (every pose stepped)


def test_the_operators_take_only_the_contacts_an_sp_holds(planned, monkeypatch):
    """The operators' dampers of a hypothesis in an SP take the contacts the SP's cells hold
    (:meth:`SixDofPartition.contacts_held`; on the reduced cube every SP holds all of them). Made to hold
    only the first contact of every hypothesis, a force state jams only where its reading region holds
    the reaction or where that first contact alone sticks (the frictional damper of one normal), and the
    transition model is not the one of all the contacts."""
    from pfplan.friction import friction_damper
    from pfplan.on_demand.six_dof import exit_normals
    from pfplan.operators import TOL, build_transitions

    an, _ = planned
    part, cs = an.partition, an.cs
    assert all(part.contacts_held(sp, h) is None for sp in range(len(part.sps)) for h in part.sps[sp].hypotheses)
    monkeypatch.setattr(type(part), "contacts_held",
                        lambda self, sp, h: [0] if len(self.cs.hypotheses[h].contacts) > 1 else None)
    model = build_transitions(part, an.cgraph, an.frontiers, boundary=exit_normals(part, cs.oracle))
    D, mu = part.dirs.vectors, part.task.friction
    changed = 0
    for s in part.states:
        if s.null_force:
            continue
        read = -np.min(D @ D[s.directions].T, axis=1) >= np.cos(0.5 * part.dirs.spacing) - TOL
        q = part.sp_configuration(s.sp)
        stuck = np.zeros(len(D), bool)
        for h in s.hypotheses:
            first = cs.normals_near(h, q)[:1]
            stuck |= [np.linalg.norm(friction_damper(d, first, mu)[0]) <= 1e-6 for d in D]
        assert not (model.jam[s.name] & ~read & ~stuck).any(), s.name
        changed += int((an.model.jam[s.name] != model.jam[s.name]).sum())
        changed += sum(int((an.model.successors[s.name][c] != m).sum()) for c, m in model.successors[s.name].items())
    assert changed > 0  # the cut changed the model: the dampers took it
