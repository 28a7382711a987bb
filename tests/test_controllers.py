"""Damping, stiffness and hybrid controllers closing the loop on the Drake scene (controllers/)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pydrake")

from controllers.command import Command, constant_policy  # noqa: E402
from models.trial import run_trial  # noqa: E402
from pfplan.spec import load_task  # noqa: E402

TASKS = Path(__file__).resolve().parents[1] / "tasks"
INTO_CORNER = [np.cos(np.radians(225.0)), np.sin(np.radians(225.0))]


@pytest.fixture(scope="module")
def corner():
    """The corner task, approaching at 30 mm/s (A scaled with s: same steady damping force)."""
    task = load_task(TASKS / "block_corner_2d.yaml")
    c = task.control
    speed = 0.03
    return replace(task, control=replace(c, speed=speed, admittance=c.admittance * speed / c.speed))


# ----------------------------------------------------------------------------- units


def test_force_sensor_errors_are_the_bias_and_seeded_noise(corner):
    """Held still in free space (no contact, no acceleration), the reading is the bias plus white
    noise of the given deviation per component (none where it is zero), the same for the same
    seed and another for another."""
    bias = np.array([0.1, -0.2])
    runs = [run_trial(corner, constant_policy(Command.stop()), "damping", [0.10, 0.03], ft_bias=bias,
                      ft_noise_std=std, rng=np.random.default_rng(seed), duration=4.0).f_meas
            for std in (0.05, [0.0, 0.2]) for seed in ([4, 7], [4, 7], [5, 7])]
    for k, std in enumerate((np.array([0.05, 0.05]), np.array([0.0, 0.2]))):
        same, again, other = runs[3 * k:3 * k + 3]
        assert np.array_equal(same, again) and not np.array_equal(same, other)
        noise = same - bias
        assert noise.shape == (200, 2)
        for i in range(2):
            if std[i] == 0:
                assert np.all(noise[:, i] == 0)
            else:  # 200 samples: the deviation within 25 %, the mean within 4 standard errors
                assert np.std(noise[:, i]) == pytest.approx(std[i], rel=0.25)
                assert abs(noise[:, i].mean()) < 4 * std[i] / np.sqrt(200)


def test_command_checks_its_spec():
    cmd = Command.damping([3.0, -4.0], 0.01, 0.002, state="aO")
    assert np.allclose(cmd.direction, [0.6, -0.8])
    with pytest.raises(ValueError, match="expected a DampingSpec"):
        Command("damping", {"direction": [1, 0], "speed": 0.01})
    with pytest.raises(ValueError, match="expected a HybridSpec"):
        Command("hybrid", cmd.spec)
    with pytest.raises(ValueError, match="expected None"):
        Command("stop", cmd.spec)
    with pytest.raises(ValueError, match="mode"):
        Command("position")
    with pytest.raises(ValueError, match="non-zero"):
        Command.stiffness([0, 0], 2000.0, 0.002)
    assert Command.stop().direction is None


def test_controller_refuses_other_modes(corner):
    with pytest.raises(ValueError, match="executes 'damping'"):
        run_trial(corner, constant_policy(Command.stiffness([1, 0], 2000.0, 0.002)), "damping", [0.10, 0.03],
                  duration=0.05)


# ----------------------------------------------------------------------------- closed loop


def test_damping_push_on_floor_reaches_s_over_A(corner):
    """Resting on the floor, pushing down: the law's equilibrium s + A·f̂_y = 0 gives f̂_y = s/A.

    The velocity reference is integrated by a stiff servo, so the equilibrium is exact; its
    time constant is (1 + A·Kd)/(A·Kp) ≈ 20 ms, so after 1 s only noise-free round-off is left:
    1 % is generous. The part is at rest there, so the F/T reading (which also carries the
    part's inertial load) equals the true contact force.
    """
    c = corner.control
    log = run_trial(corner, constant_policy(Command.damping([0.0, -1.0], c.speed, c.admittance)), "damping",
                    [0.10, 0.002], duration=1.0)
    expected = c.speed / c.admittance
    f = log.f_meas[-10:].mean(axis=0)
    assert f[1] > 0  # the floor pushes the part up (+y)
    assert f[1] == pytest.approx(expected, rel=0.01)
    assert abs(f[0]) < 0.01 * expected
    assert log.f_true[-1] == pytest.approx(log.f_meas[-1], abs=0.01 * expected)
    assert log.contacts == ["floor"]


def _settled(t_after: float):
    """stop_fn: end the run ``t_after`` s after the F/T first shows both walls (> 1 N each)."""
    seen = {}

    def stop(t, q, f):
        if "t" not in seen and f[0] > 1.0 and f[1] > 1.0:
            seen["t"] = t
        return "t" in seen and t >= seen["t"] + t_after

    return stop


def _hybrid_policy(c):
    """Force-control the normals the F/T shows (> 0.5 N), move into the corner along the rest."""
    def policy(t, q, f):
        basis = [b for b, fi in (([0.0, 1.0], f[1]), ([1.0, 0.0], f[0])) if fi > 0.5]
        return Command.hybrid(basis, c.force, INTO_CORNER, c.speed, state=f"h{len(basis)}")
    return policy


@pytest.mark.parametrize("mode", ["damping", "stiffness", "hybrid"])
def test_into_the_corner(corner, mode):
    """From (0.10, 0.03) along 225°: ends truly touching floor and wall, at the mode's force.

    Expected steady contact forces, each wall (the direction is at 45° to both):
    damping s·cos45°/A; stiffness K·ℓ·cos45° (the setpoint's lead is clamped to ℓ along δ);
    hybrid F_d. Tolerances: 3 % damping and hybrid (exact equilibria, 0.3 s to settle),
    10 % stiffness (the lead's direction tilts with the residual motion).
    """
    c = corner.control
    policy = {"damping": constant_policy(Command.damping(INTO_CORNER, c.speed, c.admittance)),
              "stiffness": constant_policy(Command.stiffness(INTO_CORNER, c.stiffness, c.lead)),
              "hybrid": _hybrid_policy(c)}[mode]
    log = run_trial(corner, policy, mode, [0.10, 0.03], duration=8.0, stop_fn=_settled(0.3),
                    rng=np.random.default_rng(3), ft_noise_std=0.02)
    assert log.outcome == "stopped", f"never saw both contacts; q = {log.q[-1]}, f = {log.f_meas[-1]}"
    assert log.contacts == ["floor", "wall"]
    assert np.all(np.abs(log.q[-1]) < 1e-4)  # in the corner (offset 0), to the contact compliance
    expected = {"damping": c.speed * np.sqrt(0.5) / c.admittance,
                "stiffness": c.stiffness * c.lead * np.sqrt(0.5),
                "hybrid": c.force}[mode]
    tol = 0.10 if mode == "stiffness" else 0.03
    assert log.f_true[-1] == pytest.approx([expected, expected], rel=tol)


def test_stiffness_bounds_the_force_by_K_lead(corner):
    """Pushing straight into the floor for 1 s: the setpoint stops ℓ ahead, the force at K·ℓ."""
    c = corner.control
    log = run_trial(corner, constant_policy(Command.stiffness([0.0, -1.0], c.stiffness, c.lead)), "stiffness",
                    [0.10, 0.002], duration=1.0)
    assert log.f_true[-1, 1] == pytest.approx(c.stiffness * c.lead, rel=0.03)
    assert log.f_true[-50:, 1].max() <= c.stiffness * c.lead * 1.03


def test_offset_environment_is_unknown_to_the_robot(corner):
    """With the corner shifted by (+2, +1) mm, damping still ends in it, at q ≈ the offset."""
    c = corner.control
    offset = np.array([0.002, 0.001, 0.0])
    log = run_trial(corner, constant_policy(Command.damping(INTO_CORNER, c.speed, c.admittance)), "damping",
                    [0.03, 0.02], offset_W=offset, duration=4.0, stop_fn=_settled(0.2))
    assert log.contacts == ["floor", "wall"]
    assert log.q[-1] == pytest.approx(offset[:2], abs=1e-4)


def test_accommodating_hybrid_yields_to_a_contact_its_basis_does_not_hold(corner):
    """Force control on the wall alone (basis x), the motion along 225° off it runs into the floor, which the
    basis does not hold: the plan's spec presses the floor up to the servo's lead bound, the run-time
    (six-dof) spec's motion subspace yields as the damping law does, so the floor's force settles at
    ``s·|P⊥δ|/A`` and the wall's at ``F_d`` (3 %, exact equilibria); with y held it does not yield there."""
    from pfplan.plan_model import AccommodatingHybridSpec, HybridSpec

    c = corner.control
    plain = HybridSpec(((1.0, 0.0),), c.force, tuple(INTO_CORNER), c.speed)
    yielding = AccommodatingHybridSpec(((1.0, 0.0),), c.force, tuple(INTO_CORNER), c.speed, admittance=c.admittance)
    held = AccommodatingHybridSpec(((1.0, 0.0),), c.force, tuple(INTO_CORNER), c.speed, admittance=c.admittance,
                                   held=(1,))
    floor = {}
    for name, spec in (("plain", plain), ("yielding", yielding), ("held", held)):
        log = run_trial(corner, constant_policy(Command("hybrid", spec)), "hybrid", [0.002, 0.01], duration=8.0,
                        stop_fn=_settled(0.5))
        assert log.outcome == "stopped" and log.contacts == ["floor", "wall"], name
        floor[name] = log.f_true[-1, 1]
        if name == "yielding":
            assert log.f_true[-1] == pytest.approx([c.force, c.speed * np.sqrt(0.5) / c.admittance], rel=0.03)
    assert floor["plain"] > 3 * floor["yielding"]
    assert floor["held"] > 3 * floor["yielding"]  # a held dof does not yield: y pressed as by the plan's spec
