"""The state-space interface (pfplan/state_space.py): the dense implementation, and the
central invariant of the PF-states: a true contact measured within the uncertainty
classifies to a state containing it (DESIGN.md §3)."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from conftest import ROOT, analysis
from pfplan.state_space import DenseStateSpace, StateSpace

TASKS_2D = ["block_corner_2d.yaml", "chamfer_slot_2d.yaml", "peg_hole_2d.yaml"]


def _turn(v: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


@settings(max_examples=400, deadline=None, derandomize=True)
@given(task=st.sampled_from(TASKS_2D), pick=st.integers(0, 10**6), sample=st.integers(0, 10**6),
       offset=st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
       weights=st.lists(st.floats(0, 1), min_size=3, max_size=3), turn=st.floats(-1, 1),
       pressed=st.booleans(), magnitude=st.floats(0, 1))
def test_a_true_contact_measured_within_u_classifies_to_a_state_containing_it(task, pick, sample, offset, weights,
                                                                               turn, pressed, magnitude):
    """A true configuration on ``C_h`` (a contact-space sample of hypothesis ``h``), measured
    off by at most U per dof, with a force within U_phi of ``N_h`` (or a reading below U_M),
    is in a state whose hypotheses hold ``h``. The force direction is turned by at most
    U_phi less half a candidate spacing: the force label is decided at the nearest candidate
    direction, so that is the resolution the dense method promises."""
    an = analysis(str(ROOT / "tasks" / task))
    cs, space, unc = an.cs, an.space, an.task.uncertainty
    h = 1 + pick % (len(cs.hypotheses) - 1)
    hyp = cs.hypotheses[h]
    q = hyp.points[sample % len(hyp.points)]
    q_hat = q + np.asarray(offset) * cs.U
    if pressed:
        f = np.asarray(weights[:len(hyp.normals)]) @ hyp.normals  # a force of the cone N_h
        assume(np.linalg.norm(f) > 1e-6)
        f = _turn(f / np.linalg.norm(f), turn * (unc.force_angle - 0.5 * space.dirs.spacing))
        f_hat = f * unc.force_magnitude * (1.0 + 1e-6 + 9.0 * magnitude)
    else:
        f_hat = np.array([1.0, 0.0]) * unc.force_magnitude * magnitude
    s = space.classify(q_hat, f_hat)
    assert s is not None, (hyp.name, q, q_hat, f_hat)
    assert h in s.hypotheses, (hyp.name, s.name)
    assert s.null_force == (not pressed)


def test_the_dense_space_is_a_state_space(shipped):
    assert isinstance(shipped.space, DenseStateSpace)
    assert isinstance(shipped.space, StateSpace)


def test_classification_agrees_with_the_label_and_the_sp_of_a_configuration(shipped):
    space = shipped.space
    rng = np.random.default_rng(5)
    ws = np.asarray(shipped.task.workspace)
    um = shipped.task.uncertainty.force_magnitude
    for _ in range(200):
        q = ws[:, 0] + rng.random(len(ws)) * (ws[:, 1] - ws[:, 0])
        f = rng.normal(size=len(ws)) * 2 * um
        s, sp, label = space.classify(q, f), space.sp_of(q), space.label(q)
        if sp is None:  # outside the uncertain contact subspace: impossible
            assert s is None
            continue
        if s is None:  # else only a force no hypothesis of the label can give is impossible
            assert np.linalg.norm(f) > um
            continue
        assert s.sp == sp and s.null_force == (np.linalg.norm(f) <= um)
        held = set(shipped.cs.hypotheses_of(label))
        assert set(s.hypotheses) <= held and (not s.null_force or set(s.hypotheses) == held)


def test_neighbours_successors_and_frontier_normals_are_those_of_the_cgraph(shipped):
    space, g = shipped.space, shipped.cgraph
    for s in space.states:
        assert sorted(space.neighbours(s.name)) == sorted(g.neighbors(s.name))
        succ = space.successors(s.name)
        assert set(succ) <= set(space.neighbours(s.name))
        every = np.ones(len(space.dirs), bool)
        assert space.successor_set(s.name, every) == {c for c, m in succ.items() if m.any()}
        for c in space.neighbours(s.name):
            normals = space.frontier_normals(s.name, c)
            t = space.state(c)
            if t.sp == s.sp:
                assert normals.shape == (0, shipped.task.n)
            else:  # a frontier of dimension n-1 has unit normals
                assert len(normals) and np.allclose(np.linalg.norm(normals, axis=1), 1.0)


def test_the_initial_states_hold_every_observation_of_the_start_region(shipped):
    """Every measured configuration the start region can give (start +- spread, then +- U)
    lies in the SP of one of the initial states."""
    space, task = shipped.space, shipped.task
    initial = space.initial_states()
    assert initial and all(space.state(n).null_force for n in initial)
    sps = {space.state(n).sp for n in initial}
    half = np.asarray(task.start.spread) + shipped.cs.U
    rng = np.random.default_rng(11)
    c = np.asarray(task.start.configuration)
    for q in c + (2 * rng.random((150, task.n)) - 1) * half:
        sp = space.sp_of(q)
        assert sp is None or sp in sps, q


def test_goal_states_are_the_states_flagged_goal(shipped):
    space = shipped.space
    assert space.goal_states() == {s.name for s in space.states if s.goal} != set()


def test_a_part_pressed_into_a_concave_corner_comes_to_rest(corner):
    space = corner.space
    into = -np.array([1.0, 1.0]) / np.sqrt(2)
    assert space.comes_to_rest("abAB", into)
    assert not space.comes_to_rest("aA", into)  # on the floor alone it slides towards the wall
