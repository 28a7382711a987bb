"""The control law as one Drake diagram (controllers/law.py): its formulas, the modes' terms, the F/T reading."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("pydrake")

from controllers.law import _memory_value, evaluate, law_diagram, pack, parameter_size, stop_parameters  # noqa: E402

TASKS = Path(__file__).resolve().parents[1] / "tasks"
DT = 4e-3
_DIAGRAMS: dict = {}


def _law(scales: tuple):
    if scales not in _DIAGRAMS:
        _DIAGRAMS[scales] = law_diagram(np.array(scales), DT)
    return _DIAGRAMS[scales]


def _context(law, parameters, r, q, f, f_last):
    """A context of the law diagram with these inputs and memory (reference ``r``, last reading ``f_last``)."""
    ctx = law.CreateDefaultContext()
    law.GetInputPort("configuration").FixValue(ctx, q)
    law.GetInputPort("reading").FixValue(ctx, f)
    law.GetInputPort("parameters").FixValue(ctx, parameters)
    memory = law.GetSubsystemByName("memory")
    law.GetMutableSubsystemContext(memory, ctx).get_mutable_abstract_state(0).set_value(_memory_value(r, f_last))
    return ctx


def _drake_law(scales, parameters, r, q, f, f_last) -> np.ndarray:
    """The diagram's desired state for these inputs and memory."""
    law = _law(tuple(scales))
    ctx = _context(law, parameters, r, q, f, f_last)
    assert np.array_equal(law.GetOutputPort("reference").Eval(ctx), r)
    return law.GetOutputPort("desired_state").Eval(ctx).copy()


def _vectors(n, scale=1.0):
    return st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n).map(lambda v: scale * np.array(v))


@st.composite
def _cases(draw):
    n = draw(st.integers(1, 6))
    scales = draw(st.lists(st.sampled_from([1.0, 0.004, 0.02]), min_size=n, max_size=n))
    p = pack(n, c=draw(_vectors(n, 0.05)), G=draw(_vectors(n * n, 0.01)), lead=draw(st.sampled_from([0.0, 1e-4, 5e-3])),
             hold=draw(_vectors(n, 0.01)), m=draw(_vectors(n)), rho=draw(_vectors(n)), nu=draw(_vectors(n)))
    r, q = draw(_vectors(n, 0.01)), draw(_vectors(n, 0.01))
    return scales, p, r, q, draw(_vectors(n, 10.0)), draw(_vectors(n, 10.0))


@settings(max_examples=40, deadline=None)
@given(_cases())
def test_the_diagram_computes_the_documented_law(case):
    """Whatever the terms (the lead clamped or not, ℓ = 0 included), the C++ diagram gives the
    module doc's formulas, as numpy computes them, to round-off."""
    scales, p, r, q, f, f_last = case
    assert len(p) == parameter_size(len(scales))
    _, want = evaluate(scales, DT, p, r, q, f, f_last)
    assert _drake_law(scales, p, r, q, f, f_last) == pytest.approx(want, rel=1e-9, abs=1e-12)


def _clamp(r, q, bound, s):
    """The former Python law's lead clamp: ``r`` moved towards ``q`` until ``|(r − q)∘s| ≤ bound``."""
    d = (r - q) * s
    norm = np.sqrt(d @ d)
    return q + (d * bound / norm if norm > bound else d) / s


def _controller(mode, scales, kp):
    from controllers.registry import CONTROLLERS

    return CONTROLLERS[mode](lambda t, q, f: None, scales, kp, 0.01, force_gain=0.002)


SCALES = np.array([1.0, 1.0, 0.02])  # x, z and a turn of L = 2 cm
KP = 1e4 * SCALES ** 2


@pytest.mark.parametrize("seed", range(5))
def test_the_modes_terms_give_the_former_laws(seed):
    """With the same reading this step and the last, each mode's terms (controllers/*.py) give the
    former Python law of one 4 ms period: damping ``v = (s·δ + A f̂)/s``, hybrid ``v = (s·P⊥δ −
    k_f Bᵀ(F_d − B f̂))/s``, each as ``[clamp(r + v dt), v]``; stiffness ``[q + (K/Kp)(x_d − q), 0]``
    with ``x_d = clamp(r + speed·δ/s dt)``; stop ``[hold, 0]`` with the reference following ``q``."""
    from pfplan.bases import orthonormal_basis
    from controllers.command import Command

    rng = np.random.default_rng(seed)
    r, q, f = rng.normal(0, 2e-3, 3), rng.normal(0, 2e-3, 3), rng.normal(0, 5.0, 3)
    delta = rng.normal(size=3)
    lead = 0.005
    cmd = Command.damping(delta, 0.01, 0.004)
    d = np.asarray(cmd.spec.direction)
    v = (0.01 * d + 0.004 * f) / SCALES
    want = np.concatenate([_clamp(r + v * DT, q, lead, SCALES), v])
    got = evaluate(SCALES, DT, _controller("damping", SCALES, KP).terms(cmd.spec), r, q, f, f)[1]
    assert got == pytest.approx(want, rel=1e-9, abs=1e-15)

    cmd = Command.hybrid([rng.normal(size=3)], 3.0, delta, 0.01)
    B = orthonormal_basis(cmd.spec.force_basis, 3)
    d = np.asarray(cmd.spec.velocity_direction)
    v = (0.01 * (d - B.T @ (B @ d)) - 0.002 * (B.T @ (3.0 - B @ f))) / SCALES
    want = np.concatenate([_clamp(r + v * DT, q, lead, SCALES), v])
    got = evaluate(SCALES, DT, _controller("hybrid", SCALES, KP).terms(cmd.spec), r, q, f, f)[1]
    assert got == pytest.approx(want, rel=1e-9, abs=1e-15)

    cmd = Command.stiffness(delta, 500.0, 0.002)
    d = np.asarray(cmd.spec.direction)
    x_d = _clamp(r + 0.01 * d / SCALES * DT, q, 0.002, SCALES)
    want = np.concatenate([q + 500.0 / (KP / SCALES ** 2) * (x_d - q), np.zeros(3)])
    got = evaluate(SCALES, DT, _controller("stiffness", SCALES, KP).terms(cmd.spec), r, q, f, f)[1]
    assert got == pytest.approx(want, rel=1e-9, abs=1e-15)

    hold = rng.normal(0, 1e-3, 3)
    r_new, got = evaluate(SCALES, DT, stop_parameters(hold), r, q, f, f)
    assert np.array_equal(r_new, q) and np.array_equal(got, np.concatenate([hold, np.zeros(3)]))


@pytest.mark.parametrize("name", ["block_corner_2d", "peg_hole_ry"])
def test_the_drake_reading_is_the_weld_reaction(name):
    """The F/T reading built from Drake's ports (contact forces, minus the part's inertial load) is the
    weld's reaction mapped in Python (models.ft_sensor.ForceTorqueSensor), step by step, while the
    part is driven into contact, accelerating and pressing: on translations exactly; with a turn, the
    torque exactly, while the weld's translations then differ from the contact force by up to 2 N
    under 120 N pressing (our reading stays within 1.6 N of it; not traced: the reaction wrench is
    expressed in the part's frame of the step's start, the weld map rotates it by the pose after)."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    from models.scene import TIME_STEP, build_scene
    from pfplan.spec import load_task

    task = load_task(TASKS / f"{name}.yaml")
    scene = build_scene(task, weld_sensor=True)
    q0 = np.asarray(task.start.configuration, float)
    down = np.zeros(task.n)
    down[task.dofs.index("y" if "y" in task.dofs else "z")] = -1.0
    if "ry" in task.dofs:
        down[task.dofs.index("ry")] = 0.05
    times = np.array([0.0, 0.5, 1.0])
    targets = np.column_stack([np.concatenate([q0, np.zeros(task.n)]),
                               np.concatenate([q0 + 0.05 * down, np.zeros(task.n)]),
                               np.concatenate([q0 + 0.05 * down, np.zeros(task.n)])])
    builder = DiagramBuilder()
    sub = builder.AddSystem(scene.diagram)
    source = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(times, targets)))
    builder.Connect(source.get_output_port(), sub.GetInputPort("desired_state"))
    sim = Simulator(builder.Build())
    scene.set_configuration(sim.get_mutable_context(), q0)
    ctx = sub.GetMyContextFromRoot(sim.get_context())
    ours, weld, true = [], [], []
    for k in range(1, 200):
        sim.AdvanceTo(k * TIME_STEP)
        for out, port in ((ours, "generalized_force"), (weld, "weld_generalized_force"), (true, "true_generalized_force")):
            out.append(sub.GetOutputPort(port).Eval(ctx).copy())
    ours, weld, true = np.array(ours), np.array(weld), np.array(true)
    touching = np.abs(true).max(axis=1) > 0
    assert touching.sum() > 20  # it pressed for a while
    # free (accelerating, decelerating): the inertial loads agree (to 2 % of the largest with a turn)
    free_scale = 0.02 * np.abs(weld[~touching]).max() if any(task.rotational) else 1e-9
    assert ours[~touching] == pytest.approx(weld[~touching], rel=1e-6, abs=free_scale)
    if not any(task.rotational):
        assert ours == pytest.approx(weld, rel=1e-9, abs=1e-9)
    else:
        turn = np.array(task.rotational)
        assert ours[:, turn] == pytest.approx(weld[:, turn], rel=1e-9, abs=1e-9)
        assert np.abs(ours - weld)[:, ~turn].max() <= 0.02 * np.abs(true).max()


@pytest.mark.parametrize("seed", range(5))
def test_the_accommodating_hybrid_terms_add_the_admittance_off_the_basis_but_along_held_dofs(seed):
    """An AccommodatingHybridSpec's terms give the hybrid law plus ``A·D·P⊥f̂``, ``D`` the identity with the held
    dofs' rows zeroed: ``v = (s·P⊥δ − k_f Bᵀ(F_d − B f̂) + A·D·P⊥f̂)/s``."""
    from pfplan.bases import orthonormal_basis
    from pfplan.plan_model import AccommodatingHybridSpec

    rng = np.random.default_rng(seed)
    r, q, f = rng.normal(0, 2e-3, 3), rng.normal(0, 2e-3, 3), rng.normal(0, 5.0, 3)
    delta = rng.normal(size=3)
    delta /= np.linalg.norm(delta)
    basis = rng.normal(size=3)
    basis /= np.linalg.norm(basis)
    for held in ((), (2,)):
        spec = AccommodatingHybridSpec((tuple(basis),), 3.0, tuple(delta), 0.01, admittance=0.004, held=held)
        B = orthonormal_basis(spec.force_basis, 3)
        P = np.eye(3) - B.T @ B
        D = np.eye(3)
        D[list(held)] = 0.0
        v = (0.01 * (P @ delta) - 0.002 * (B.T @ (3.0 - B @ f)) + 0.004 * D @ P @ f) / SCALES
        want = np.concatenate([_clamp(r + v * DT, q, 0.005, SCALES), v])
        got = evaluate(SCALES, DT, _controller("hybrid", SCALES, KP).terms(spec), r, q, f, f)[1]
        assert got == pytest.approx(want, rel=1e-9, abs=1e-15), held


def _both_stages(scales, monkeypatch):
    """The law of ``scales`` built with its lead, clamp and outputs as one symbolic system and as three."""
    import controllers.law as law_module

    combined = law_diagram(np.array(scales), DT)
    monkeypatch.setattr(law_module, "COMBINED_MAX_DOFS", 0)
    staged = law_diagram(np.array(scales), DT)
    monkeypatch.undo()
    assert len(combined.GetSystems()) < len(staged.GetSystems())
    return combined, staged


def _outputs_of(law, parameters, r, q, f, f_last) -> bytes:
    """The desired state and the new reference (latched for the next step) as bytes."""
    ctx = _context(law, parameters, r, q, f, f_last)
    split = law.GetSubsystemByName("desired_out")
    new_reference = split.get_output_port(0).Eval(law.GetSubsystemContext(split, ctx))
    return law.GetOutputPort("desired_state").Eval(ctx).tobytes() + new_reference.tobytes()


@pytest.mark.parametrize("scales", [(1.0, 1.0), (1.0, 1.0, 0.02), (1.0, 0.004), (1.0, 1.0, 1.0)])
def test_the_combined_stage_gives_the_staged_floats(scales, monkeypatch):
    """Up to COMBINED_MAX_DOFS the lead, its clamp and the outputs are one symbolic system: the same floats bit for
    bit as the MatrixGain and the two symbolic systems it replaces, the lead clamped or not, ℓ = 0 (stop) included,
    in every mode's pattern of terms (not for arbitrary ``h, m, ρ`` together, which no mode sends: a first version
    of this test drew those and found other last bits of ``q_d``)."""
    combined, staged = _both_stages(scales, monkeypatch)
    n = len(scales)
    rng = np.random.default_rng(11)
    for k in range(3000):
        size = rng.choice([1e-5, 1e-3, 1e-2])
        lead = rng.choice([0.0, 1e-4, 5e-3, 1.0])
        ones = np.ones(n)
        # the modes' patterns (controllers.damping, .hybrid, .stiffness, stop): velocity laws m = ρ = ν = 1, h = 0;
        # stiffness m = 1, ρ = K/Kp, ν = h = 0; stop all zero but h
        pattern = k % 3
        m, rho, nu = ((ones, ones, ones) if pattern == 0 else (ones, rng.uniform(0.1, 3.0, n), 0 * ones) if pattern == 2
                      else (0 * ones,) * 3)
        hold = size * rng.normal(size=n) if pattern == 1 else 0 * ones
        p = pack(n, c=0.03 * rng.normal(size=n), G=0.01 * rng.normal(size=n * n), lead=lead if pattern != 1 else 0.0,
                 hold=hold, m=m, rho=rho, nu=nu)
        r, q = size * rng.normal(size=n), size * rng.normal(size=n)
        f, f_last = 5 * rng.normal(size=n), 5 * rng.normal(size=n)
        assert _outputs_of(combined, p, r, q, f, f_last) == _outputs_of(staged, p, r, q, f, f_last), (k, scales)


@settings(max_examples=40, deadline=None)
@given(_cases())
def test_the_law_with_its_terms_in_parts_is_the_law(case):
    """The trial's law (terms in three parts, no demultiplexer) gives the one-vector law's desired state bit for bit,
    and the controller's ``parameters`` output is its three parts joined."""
    from controllers.law import PARAMETER_PARTS, parameter_parts
    from controllers.registry import CONTROLLERS

    scales, p, r, q, f, f_last = case
    n = len(scales)
    diagram = law_diagram(np.array(scales), DT, split_parameters=True)
    ctx = diagram.CreateDefaultContext()
    diagram.GetInputPort("configuration").FixValue(ctx, q)
    diagram.GetInputPort("reading").FixValue(ctx, f)
    sizes = np.cumsum((0,) + parameter_parts(n))
    for i, name in enumerate(PARAMETER_PARTS):
        diagram.GetInputPort(name).FixValue(ctx, p[sizes[i]:sizes[i + 1]])
    memory = diagram.GetSubsystemByName("memory")
    diagram.GetMutableSubsystemContext(memory, ctx).get_mutable_abstract_state(0).set_value(_memory_value(r, f_last))
    assert np.array_equal(diagram.GetOutputPort("desired_state").Eval(ctx), _drake_law(scales, p, r, q, f, f_last))
    ctl = CONTROLLERS["damping"](lambda t, q, f: None, np.array(scales), np.ones(n), 0.01, q0=q)
    cctx = ctl.CreateDefaultContext()
    ctl.reset(cctx, q)
    parts = [ctl.GetOutputPort(name).Eval(cctx) for name in PARAMETER_PARTS]
    assert np.array_equal(np.concatenate(parts), ctl.GetOutputPort("parameters").Eval(cctx))
    assert np.array_equal(ctl.GetOutputPort("parameters").Eval(cctx), stop_parameters(q))


@pytest.mark.parametrize("mode", ["damping", "hybrid"])
def test_the_controller_writes_each_commands_terms(mode):
    """Whatever the commands in turn (a new spec each decision, as the spiral sends; the same spec again; a stop;
    specs whose lead and ``[h, m, ρ, ν]`` parts equal the last ones, written only when changed), the controller's
    terms after each decision are those of its command: ``terms(spec)``, or the stop's hold of the measured pose."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from controllers.command import Command
    from controllers.registry import CONTROLLERS

    rng = np.random.default_rng(2)
    q = np.array([0.01, -0.02, 0.03])

    def command():
        d = rng.standard_normal(3)
        if mode == "damping":
            return Command.damping(d, float(rng.uniform(0.001, 0.01)), 0.002)
        return Command.hybrid([rng.standard_normal(3)], 2.0, d, float(rng.uniform(0.001, 0.01)))

    seq = [command() for _ in range(6)]
    seq = [seq[0], seq[0], seq[1], Command.stop(), seq[2], seq[2], seq[3], seq[4], Command.stop(), seq[5], seq[1]]
    calls = iter(seq)
    b = DiagramBuilder()
    ctl = b.AddSystem(CONTROLLERS[mode](lambda t, q_, f: next(calls), SCALES, KP, 0.01, force_gain=0.002, q0=q))
    src = b.AddSystem(ConstantVectorSource(np.concatenate([q, np.zeros(3), q])))
    b.Connect(src.get_output_port(), ctl.observation_port)
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = ctl.GetMyContextFromRoot(sim.get_mutable_context())
    ctl.reset(ctl.GetMyMutableContextFromRoot(sim.get_mutable_context()), q)
    sim.Initialize()
    for k, cmd in enumerate(seq):
        sim.AdvanceTo(0.01 * k + 0.005)  # past the decision at 0.01 k
        want = stop_parameters(q) if cmd.mode == "stop" else ctl.terms(cmd.spec)
        assert np.array_equal(ctl.GetOutputPort("parameters").Eval(ctx), want), k
