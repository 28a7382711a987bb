"""The hybrid force ceiling (pfplan/force_ceiling.py, issue 8): the executor's specs and the Drake push it bounds."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from pfplan.executor import Executor
from pfplan.plan_model import AccommodatingHybridSpec, DampingSpec, HybridSpec
from pfplan.pipeline import solve
from pfplan.run_operators import Operators

ON_FLOOR = np.array([0.08, 0.0005])  #: aA pressed (0, 4) N; its hybrid spec: force along y, velocity along -x
ABOVE_FLOOR = np.array([0.08, 0.002])  #: aO with no force


def _ex(an, mode="hybrid", **control):
    if control:
        an = replace(an, task=replace(an.task, control=replace(an.task.control, **control)))
    return Executor(an, Operators.from_solution(an, solve(an)), mode)


def test_hybrid_motion_yields_once_a_velocity_controlled_row_reads_past_the_force_limit(corner):
    """On the floor (aA) the wall, which the state does not model, pushes back along the velocity-controlled x:
    8 N there leaves the spec alone, 12 N (past the default 10 N) makes x yield at the damping law's A for the rest
    of the hold, whatever the later readings; 30 N along the force-controlled y is no excess. A task's
    ``control.force_limit`` moves the ceiling; damping is never touched."""
    c = corner.task.control
    assert c.force_limit == 10.0
    ex = _ex(corner)
    plan = ex.decide(0.0, ON_FLOOR, np.array([0.0, 4.0])).spec
    assert type(plan) is HybridSpec and plan.force_basis == ((0.0, 1.0),)
    assert ex.decide(0.01, ON_FLOOR, np.array([0.0, 30.0])).spec is plan
    assert ex.decide(0.02, ON_FLOOR, np.array([8.0, 4.0])).spec is plan
    d = ex.decide(0.03, ON_FLOOR, np.array([12.0, 4.0]))
    assert d.state == "aA" and isinstance(d.spec, AccommodatingHybridSpec)
    assert d.spec.admittance == c.admittance and d.spec.held == ()
    assert (d.spec.force_basis, d.spec.velocity_direction, d.spec.force) == (plan.force_basis,
                                                                          plan.velocity_direction, plan.force)
    assert ex.decide(0.04, ON_FLOOR, np.array([0.0, 4.0])).spec == d.spec
    higher = _ex(corner, force_limit=15.0)
    own = higher.decide(0.0, ON_FLOOR, np.array([0.0, 4.0])).spec
    assert higher.decide(0.01, ON_FLOOR, np.array([12.0, 4.0])).spec is own
    damped = _ex(corner, mode="damping")
    damped.decide(0.0, ON_FLOOR, np.array([0.0, 4.0]))
    assert type(damped.decide(0.01, ON_FLOOR, np.array([40.0, 4.0])).spec) is DampingSpec


def test_a_new_state_takes_its_own_spec_back(corner):
    """The yield lasts the hold: entering another state gives that state's spec as planned."""
    ex = _ex(corner)
    ex.decide(0.0, ON_FLOOR, np.array([0.0, 4.0]))
    assert isinstance(ex.decide(0.01, ON_FLOOR, np.array([12.0, 4.0])).spec, AccommodatingHybridSpec)
    for k in range(2):  # confirmed: aO
        d = ex.decide(0.02 + 0.01 * k, ABOVE_FLOOR, np.zeros(2))
    assert d.state == "aO" and type(d.spec) is HybridSpec


def test_under_the_ceiling_a_contact_off_the_basis_is_pressed_at_the_damping_push_not_the_lead_bound():
    """Drake: the wall force-controlled (basis x), the motion along 225° runs into the floor, which the basis does not
    hold. The plan's spec presses the floor up to the servo's lead bound (about 50 N); under the ceiling the floor's
    push passes the limit once, then the motion yields and the push settles at ``s·|P⊥δ|/A`` (3.5 N), the wall's at
    ``F_d``."""
    pytest.importorskip("pydrake")
    from controllers.command import Command
    from models.trial import run_trial
    from pfplan.force_ceiling import ForceCeiling
    from pfplan.spec import load_task
    from tests.conftest import ROOT

    task = load_task(ROOT / "tasks" / "block_corner_2d.yaml")
    c = task.control
    into = (float(np.cos(np.radians(225.0))), float(np.sin(np.radians(225.0))))
    plain = HybridSpec(((1.0, 0.0),), c.force, into, c.speed)
    peaks, last = {}, {}
    for name, limit in (("plain", np.inf), ("ceiling", c.force_limit)):
        ceiling = ForceCeiling(replace(c, force_limit=limit), (False, False))
        policy = lambda t, q, f: Command("hybrid", ceiling.spec(plain, f))  # noqa: E731
        log = run_trial(task, policy, "hybrid", [0.002, 0.01], duration=1.5)
        assert log.contacts == ["floor", "wall"], name
        peaks[name], last[name] = float(log.f_true[:, 1].max()), log.f_true[-1]
    assert peaks["plain"] > 40.0
    assert peaks["ceiling"] < 1.5 * c.force_limit
    assert last["ceiling"] == pytest.approx([c.force, c.speed * np.sqrt(0.5) / c.admittance], rel=0.05)


def test_the_module_examples_hold():
    import doctest

    import pfplan.force_ceiling

    assert doctest.testmod(pfplan.force_ceiling).failed == 0
