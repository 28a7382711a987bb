"""The wedge rule of the exact friction cones under a turn (:mod:`pfplan.wedge_jams`, issue 8).

The rule is asked on the rows where one contact keeps the round cone's hold (:data:`pfplan.damper_motion.ROUND_STICKS`)
and the exact cone turns the part (:attr:`pfplan.damper_motion.DamperMotion.freed`). The contact of peg_tilt_3dof's
state ``dfD`` at its SP (branch ``damp8b``'s trace of damping trial 9, seed 1; ``dfhD_3``, the state of damping
trials 69, 95 and stiffness 32, 69, 90 on ``damp8b``, has the same contact):
the peg's lower left corner on the rim's wall, ``N = (1, 0, -0.004)``, ``T = (0, -1, 0.2)`` (scaled, rz over
0.02 m), friction 0.3; the shoulder's edge on the peg's right face, ``n2 = (-0.946, 0.139, 0.291)``.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace as NS

import numpy as np
import pytest

from pfplan.damper_motion import DamperMotion
from pfplan.wedge_jams import wedge_jams

MU = 0.3
N = np.array([1.0, 0.0, -0.004])
T = np.array([0.0, -1.0, 0.2])
N2 = np.array([-0.946, 0.139, 0.291])
#: the command of trial 9 in dfD (the round cone sticks, the exact one turns the peg clockwise about its corner)
WEDGING = np.array([-0.967, -0.216, -0.136])


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def _case(label=(0, 1, 2), formations=((3, 5),)):
    """``(part, state, at, normals, surfaces)`` for :func:`wedge_jams`: hypotheses 0 free, 1 the wall ``d``
    (surface 3), 2 the edge ``f`` (surface 5), then ``formations``; the SP's label ``label``; the state holds 1."""
    hyps = [NS(surfaces=()), NS(surfaces=(3,), convex=False), NS(surfaces=(5,), convex=False)]
    hyps += [NS(surfaces=tuple(f), convex=False) for f in formations]
    part = NS(cs=NS(hypotheses=hyps), sps={0: NS(hypotheses=tuple(label))})
    rows = {1: N, 2: N2}

    def at(h, D):
        return DamperMotion.of(hyps[h], _unit(rows[h])[None], D, {frozenset({3}): 1}, MU,
                               tangents=(T / np.linalg.norm(N))[None])

    return part, NS(sp=0, hypotheses=(1,)), at, (lambda h: _unit(rows[h])[None]), (lambda h: hyps[h].surfaces)


def _flags(D, **kw):
    part, s, at, normals, surfaces = _case(**kw)
    D = np.array([_unit(d) for d in D])
    return wedge_jams(part, s, lambda h: at(h, D), normals, surfaces, D).tolist()


def test_a_freed_turn_into_a_surface_whose_formation_the_label_lacks_is_a_jam():
    """Trial 9's command: the round cone sticks it (torque share off the fan's plane but within atan 0.3 of N),
    the exact cone turns the peg about its corner, into the shoulder's edge; ``{d, f}`` is a formation of the
    contact space but not of the SP's label, so it is a jam. Its turn reversed (also stuck on the round cone,
    also freed) turns away from the edge: not a jam."""
    away = WEDGING * np.array([1.0, 1.0, -1.0])
    assert _flags([WEDGING, away]) == [True, False]


def test_the_round_hold_keeps_the_exact_turn_as_freed():
    """The damper table holds the command (the round cone's stop) and keeps the exact cone's turn about the corner
    on those rows only: ``freed`` is zero where the round cone slides."""
    part, s, at, normals, surfaces = _case()
    slides = np.array([-0.941, -0.23, -0.248])
    D = np.array([_unit(WEDGING), _unit(slides)])
    dh = at(1, D)
    assert np.allclose(dh.V[0], 0.0) and np.linalg.norm(dh.freed[0]) > 0.1
    assert np.allclose(dh.freed[1], 0.0) and np.linalg.norm(dh.V[1]) > 0.1


def test_no_wedge_jam_where_the_label_has_the_formation_or_no_formation_exists():
    """With ``{d, f}`` in the SP's label a state holds the wedge (the same-SP rules answer for it); with no
    formation of the two in the contact space the two contacts cannot be met together."""
    assert _flags([WEDGING], label=(0, 1, 2, 3)) == [False]
    assert _flags([WEDGING], formations=()) == [False]
    assert _flags([WEDGING], label=(0, 1)) == [False]  # the edge not in the label: nothing to run into


def test_no_wedge_jam_where_the_round_cone_already_moves_or_the_exact_cone_sticks():
    """The rule is asked only of the directions the exact cone frees: a command the round cone slides (the
    fix's central direction of dfD, torque share 0.36 of the push) keeps the rules the round cone had, and one
    inside the exact fan sticks on both."""
    slides = np.array([-0.941, -0.23, -0.248])
    inside = -(N + 0.1 * T)
    assert _flags([slides, inside]) == [False, False]


def test_the_transition_model_asks_the_wedge_rule_only_on_the_exact_cones(monkeypatch):
    """A translational task with friction (peg_hole_2d given friction 0.3: the widened cone is exact there) never
    asks it, so plans without a turn are unchanged."""
    import dataclasses

    import pfplan.operators as operators
    from pfplan.pipeline import analyse
    from pfplan.spec import load_task

    def refuse(*a, **k):
        raise AssertionError("wedge_jams asked without a turn")

    monkeypatch.setattr(operators, "wedge_jams", refuse)
    task = load_task(str(Path(__file__).resolve().parents[1] / "tasks" / "peg_hole_2d.yaml"))
    analyse(dataclasses.replace(task, friction=0.3))


@pytest.mark.slow  # one analysis of peg_tilt_3dof, about 20 s
def test_peg_tilt_3dof_calls_the_wedging_command_a_jam():
    """The traces: in ``dfD`` and ``dfhD_3`` (the peg's corner on the rim's wall, SPs ``df`` and ``dfh`` without
    ``{d, f}``) the command ``(-0.967, -0.216, -0.136)`` jams; without the wedge rule ``dfhD_3``'s plan was that
    command (the round cone holds it, expecting the goal ``dfhDH``) and the peg turned past the workspace."""
    from pfplan.pipeline import analyse
    from pfplan.spec import load_task

    task = load_task(str(Path(__file__).resolve().parents[1] / "tasks" / "peg_tilt_3dof.yaml"))
    an = analyse(task)
    j = int(an.partition.dirs.nearest(_unit(WEDGING))[0])
    assert an.model.jam["dfD"][j] and an.model.jam["dfhD_3"][j]
