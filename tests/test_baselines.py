"""The baselines of pfplan compare in Drake: the spiral search finds a hole position control misses."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from conftest import ROOT, analysis
from pfplan.dofs import translation_W
from pfplan.trials import draw_trial

pytest.importorskip("pydrake")

PEG = str(ROOT / "tasks" / "peg_hole_2d.yaml")


def _draw_with_offset(an, offset):
    d = draw_trial(an.task, 1, 0)
    off = np.asarray(offset, float)
    return dataclasses.replace(d, offset=off, offset_W=translation_W(an.task.dofs, off))


def test_the_spiral_lands_beside_the_slot_searches_and_inserts():
    from models.baselines import insertion_direction, run_position, run_spiral

    an = analysis(PEG)
    assert insertion_direction(an) == pytest.approx([0.0, -1.0])
    draw = _draw_with_offset(an, [0.0007, 0.0])  # the slot 0.7 mm to the left of where it is believed
    rec = run_spiral(an, draw)
    assert rec["success"] and rec["reason"] is None, rec
    assert rec["phase"] == "insert"  # it had to search: the descent landed on the rim
    assert set(rec["contacts"]) >= {"bottom"}
    assert not run_position(an, draw)["success"]


def test_a_spiral_whose_radius_is_too_small_gives_up():
    from models.baselines import run_spiral

    an = analysis(PEG)
    task = an.task
    small = dataclasses.replace(task, control=dataclasses.replace(
        task.control, spiral=dataclasses.replace(task.control.spiral, radius=0.2)))
    rec = run_spiral(dataclasses.replace(an, task=small), _draw_with_offset(an, [0.0007, 0.0]))
    assert not rec["success"] and rec["reason"] == "search failed", rec


def _fake_rotating_analysis():
    """The parts of an analysis the spiral reads, for tasks/peg_hole_3dof.yaml (x y rz): one goal
    C-surface on the bottom whose sampled normal has a turn component (as under rotation)."""
    from types import SimpleNamespace

    from pfplan.geometry import dof_scales
    from pfplan.spec import load_task

    task = load_task(ROOT / "tasks" / "peg_hole_3dof.yaml")
    points = np.array([[0.0, -0.003, 0.0], [0.0001, -0.003, 0.001]])
    normal = np.array([0.0, 1.0, 0.3]) / np.linalg.norm([0.0, 1.0, 0.3])
    surface = SimpleNamespace(normal=normal, part_name="bottom", points=points)
    hyp = SimpleNamespace(surfaces=(0,), parts=frozenset({"bottom"}), points=points)
    cs = SimpleNamespace(scales=dof_scales(task), surfaces=[surface], hypotheses=[hyp])
    return SimpleNamespace(task=task, cs=cs)


def test_the_spiral_with_a_turn_searches_among_the_translations_and_lets_the_turn_comply():
    """x y rz: the insertion and the search plane lie among the translations (the spiral never
    turns the part); the turn's velocity is the admittance times the measured torque."""
    from models.baselines import SpiralPolicy, insertion_direction

    an = _fake_rotating_analysis()
    assert insertion_direction(an) == pytest.approx([0.0, -1.0, 0.0])
    A = an.task.control.admittance
    q0 = np.array([-0.002, 0.001, 0.004])  # turned 0.004 rad at the start
    policy = SpiralPolicy(an, q0)
    assert policy.basis.tolist() == [[1.0, 0.0, 0.0]]
    torque = 0.3  # N (scaled): the rim pushes the turn back
    # the approach ignores the turn (it is not position-controlled to the goal's)
    cmd = policy(0.0, q0, np.zeros(3))
    assert policy.phase == "approach" and cmd.direction[2] == 0.0
    q = np.array([0.0, 0.001, 0.004])  # above the nominal hole: the approach is done
    policy(0.01, q, np.zeros(3))
    assert policy.phase == "descend"
    q = np.array([0.0, 0.0, 0.004])
    f = np.array([0.0, 1.5, torque])  # landed on the rim: pressed up, and turned back
    cmd = policy(0.02, q, f)
    cmd = policy(0.03, q, f)
    assert policy.phase == "search"
    v = cmd.direction * cmd.spec.speed
    assert v[2] == pytest.approx(A * torque)  # the turn complies
    assert abs(v[0]) > 0  # the search moves across the insertion
    assert cmd.spec.force_basis == ((0.0, 1.0, 0.0),)  # pressed along the insertion only


@pytest.mark.slow
def test_the_spiral_inserts_the_peg_of_peg_hole_3dof():
    """The real analysis of the 3-dof peg (minutes) and a trial with the hole off by 0.4 mm and
    turned by 0.8 degrees."""
    from models.baselines import run_spiral

    an = analysis(str(ROOT / "tasks" / "peg_hole_3dof.yaml"))
    d = draw_trial(an.task, 1, 0)
    from pfplan.trials import environment_pose

    off = np.array([0.0004, 0.0, 0.014])
    draw = dataclasses.replace(d, offset=off, offset_W=translation_W(an.task.dofs, off),
                               X_WE=environment_pose(an.task, off))
    rec = run_spiral(an, draw)
    assert rec["success"] and rec["reason"] is None, rec
