"""The control law of every mode as one Drake diagram, evaluated in C++ at each plant step.

All three modes (and ``stop``) are one law whose terms are parameters, written by the
command source (:class:`controllers.base.CommandController`) only when the policy decides:

    w  = c + G f̂,   w₀ = c + G f               velocities (dof units / s): f the F/T reading (scaled N),
                                                f̂ the mean of this step's reading and the last one's
    e  = (r + w·dt − q) ∘ s                     the reference's new lead over the measured pose, scaled
    δ  = min(1, ℓ / |e|) · e / s                the lead bounded in norm by ℓ (dof units)
    r' = q + δ                                  the reference, kept for the next step
    q_d = h + m ∘ q + ρ ∘ δ,   v_d = ν ∘ w₀     the desired state sent to the plant's PD servos

with ``s`` the dof scales (:func:`pfplan.geometry.dof_scales`) and ``dt`` the law's period (the
plant's step). This is what the former Python law did at 2 ms, two periods a 4 ms plant step: the
first period still on the reading of the step before (so the reference integrates the mean of the
two), the second on the newest (its velocity is the one sent). Integrating the newest reading alone
doubles the admittance loop's gain at high frequency: a damped push on a floor
(tests/test_controllers.py) then chatters between 0 and 15 N in a three-step cycle; sending ``w``
instead of ``w₀`` makes the same push bounce under 0.05 N of noise.

The parameter vector is ``[c (n), G (n·n, row-major), ℓ, h (n), m (n), ρ (n), ν (n)]``
(:func:`parameter_size`); the modes' terms are in :mod:`controllers.damping`,
:mod:`controllers.stiffness` and :mod:`controllers.hybrid`; ``stop`` is ``c = G = 0``, ``ℓ = 0`` (so
``r' = q``), ``h`` the hold point, ``m = ρ = ν = 0``.

Built from Drake primitives (a zero-order hold of ``r`` and the reading, a ``MatrixGain`` for ``e``) and
three small ``SymbolicVectorSystem`` stages (``w`` and ``w₀``; the clamp factor; the outputs), so that
no expression is
evaluated twice (one symbolic system holding it all evaluates the norm once per output: 3.4× the
cost at six dofs). The desired state is a direct feedthrough of the measured pose: the plant's step at
``t`` takes the law evaluated on the state at ``t``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.symbolic import Variable, if_then_else, sqrt
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, BusValue, Diagram, DiagramBuilder
from pydrake.systems.primitives import (BusCreator, BusSelector, Demultiplexer, MatrixGain, Multiplexer,
                                        SymbolicVectorSystem, ZeroOrderHold)


#: the law's memory, held one step: the reference and the reading
MEMORY = ("reference", "reading")


def parameter_parts(n: int) -> tuple[int, int, int]:
    """The sizes of the parameter vector's three parts (:data:`PARAMETER_PARTS`) for ``n`` dofs."""
    return n + n * n, 1, 4 * n


#: the parts of the parameter vector, in order: the velocity terms ``[c, G]``, the lead bound ℓ, ``[h, m, ρ, ν]``
PARAMETER_PARTS = ("velocity_terms", "lead", "terms")


def parameter_size(n: int) -> int:
    """Length of the law's parameter vector for ``n`` dofs."""
    return sum(parameter_parts(n))


def pack(n: int, c=None, G=None, lead: float = 0.0, hold=None, m=None, rho=None, nu=None) -> np.ndarray:
    """The parameter vector from its terms (each defaults to zero)."""
    z = np.zeros(n)
    parts = [z if c is None else np.asarray(c, float).reshape(n),
             np.zeros(n * n) if G is None else np.asarray(G, float).reshape(n * n), [float(lead)]]
    parts += [z if x is None else np.asarray(x, float).reshape(n) for x in (hold, m, rho, nu)]
    return np.concatenate(parts)


def stop_parameters(hold: np.ndarray) -> np.ndarray:
    """``stop``: hold ``hold`` (dof units), the reference following the measured pose."""
    return pack(len(hold), hold=hold)


def _variables(name: str, k: int) -> list:
    return [Variable(f"{name}{i}") for i in range(k)]


#: up to this many dofs the lead, its clamp and the outputs are one symbolic system (:func:`_combined_stage`): the
#: same floats as the three systems of :func:`_staged_stage` (tests/test_law.py), five systems fewer for the simulator
#: at each step; beyond it the clamp's norm, evaluated once per output that uses it, would cost more than they save
COMBINED_MAX_DOFS = 3


@dataclass(frozen=True)
class _Stage:
    """The law after the velocities: its input ports (the held reference ``r``, the velocities ``[w, w₀]``, the
    lead bound ℓ, the terms ``[h, m, ρ, ν]``; those the measured pose feeds) and its output ``[r', q_d, v_d]``."""

    reference: object
    velocities: object
    lead: object
    terms: object
    configuration: tuple
    output: object


def _outputs(e: list, k, s: np.ndarray, q, w, h, m, rho, nu) -> list:
    """``[r', q_d, v_d]`` of the module doc from the lead ``e`` (scaled) and its clamp factor ``k``."""
    n = len(s)
    delta = [e[i] * k / s[i] for i in range(n)]
    return ([q[i] + delta[i] for i in range(n)] + [h[i] + m[i] * q[i] + rho[i] * delta[i] for i in range(n)]
            + [nu[i] * w[i] for i in range(n)])


def _clamp(e: list, lead):
    """The clamp factor ``min(1, ℓ / |e|)``."""
    norm = sqrt(sum(x * x for x in e))
    return if_then_else(norm > lead, lead / norm, 1.0)


def _staged_stage(add, b: DiagramBuilder, s: np.ndarray, dt: float) -> _Stage:
    """The lead as a ``MatrixGain``, its clamp and the outputs as two symbolic systems (any number of dofs)."""
    n = len(s)
    velocities = add(Demultiplexer([n, n]), "velocities")
    e, lead = _variables("e", n), Variable("lead")
    factor = add(SymbolicVectorSystem(input=e + [lead], output=[_clamp(e, lead)]), "lead_clamp")
    q, w, h, m, rho, nu = (_variables(x, n) for x in ("q", "w", "h", "m", "rho", "nu"))
    k = Variable("k")
    out = add(SymbolicVectorSystem(input=e + [k] + q + w + h + m + rho + nu,
                                   output=_outputs(e, k, s, q, w, h, m, rho, nu)), "desired")
    lead_gain = add(MatrixGain(np.hstack([np.diag(s), dt * np.diag(s), -np.diag(s)])), "lead")  # (r + w dt − q)∘s
    to_lead = add(Multiplexer([n, n, n]), "lead_in")
    to_factor = add(Multiplexer([n, 1]), "lead_clamp_in")
    to_out = add(Multiplexer([n, 1, n, n, 4 * n]), "desired_in")
    b.Connect(velocities.get_output_port(0), to_lead.get_input_port(1))
    b.Connect(to_lead.get_output_port(), lead_gain.get_input_port())
    b.Connect(lead_gain.get_output_port(), to_factor.get_input_port(0))
    b.Connect(to_factor.get_output_port(), factor.get_input_port())
    for i, source in enumerate((lead_gain, factor)):
        b.Connect(source.get_output_port(), to_out.get_input_port(i))
    b.Connect(velocities.get_output_port(1), to_out.get_input_port(3))
    b.Connect(to_out.get_output_port(), out.get_input_port())
    return _Stage(reference=to_lead.get_input_port(0), velocities=velocities.get_input_port(),
                  lead=to_factor.get_input_port(1), terms=to_out.get_input_port(4),
                  configuration=(to_lead.get_input_port(2), to_out.get_input_port(2)), output=out.get_output_port())


def _combined_stage(add, b: DiagramBuilder, s: np.ndarray, dt: float) -> _Stage:
    """The lead, its clamp and the outputs as one symbolic system: the lead ``e_i = s_i r_i + (dt s_i) w_i − s_i q_i``
    is the ``MatrixGain`` row's arithmetic (the same products summed in the same order)."""
    n = len(s)
    r, w, w0, q = (_variables(x, n) for x in ("r", "w", "w0", "q"))
    lead = Variable("lead")
    h, m, rho, nu = (_variables(x, n) for x in ("h", "m", "rho", "nu"))
    D = dt * np.diag(s)
    e = [s[i] * r[i] + D[i, i] * w[i] + (-s[i]) * q[i] for i in range(n)]
    k = _clamp(e, lead)
    out = add(SymbolicVectorSystem(input=r + w + w0 + q + [lead] + h + m + rho + nu,
                                   output=_outputs(e, k, s, q, w0, h, m, rho, nu)), "desired")
    to_out = add(Multiplexer([n, 2 * n, n, 1, 4 * n]), "desired_in")
    b.Connect(to_out.get_output_port(), out.get_input_port())
    to_out_ports = [to_out.get_input_port(i) for i in range(5)]
    return _Stage(reference=to_out_ports[0], velocities=to_out_ports[1], lead=to_out_ports[3], terms=to_out_ports[4],
                  configuration=(to_out_ports[2],), output=out.get_output_port())


@dataclass(frozen=True)
class LawPorts:
    """The law's systems in a builder (:func:`add_law`): the input ports each input feeds, its outputs, and
    its memory (start it with :func:`start_memory`)."""

    configuration: tuple  #: the input ports the measured pose ``q`` (n) feeds
    reading: tuple  #: those the F/T reading (n, scaled) feeds
    #: the input port of the law's terms (:func:`parameter_size`); None with ``split_parameters``
    parameters: object
    desired_state: object  #: the output port ``[q_d, v_d]`` (2n)
    reference: object  #: the output port ``r`` (n), held since the last step
    memory: object  #: the ``ZeroOrderHold`` of the reference and the last reading
    #: with ``split_parameters``: the input ports of the terms' three parts (:data:`PARAMETER_PARTS`), else None
    parameter_parts: tuple | None = None


def add_law(b: DiagramBuilder, scales: np.ndarray, dt: float, prefix: str = "",
            split_parameters: bool = False) -> LawPorts:
    """The law (module doc) for dofs of scales ``scales`` (n,) at period ``dt`` (s), its systems added to
    ``b`` (named with ``prefix``), not wrapped in a diagram of its own: the same systems and connections as
    :func:`law_diagram`, one diagram level fewer for the simulator to walk at each step. The caller connects
    the inputs (:class:`LawPorts`). ``split_parameters``: the terms come as their three parts
    (:attr:`LawPorts.parameter_parts`, as :class:`controllers.base.CommandController` outputs them), with no
    ``Demultiplexer`` to split one vector at each step."""
    s = np.asarray(scales, float)
    n = len(s)

    def add(system, name):
        system.set_name(prefix + name)
        return b.AddSystem(system)

    f, f_last, c, G = _variables("f", n), _variables("f_last", n), _variables("c", n), _variables("G", n * n)
    mean = [0.5 * (f[j] + f_last[j]) for j in range(n)]
    velocity = add(SymbolicVectorSystem(
        input=f + f_last + c + G, output=[c[i] + sum(G[i * n + j] * x[j] for j in range(n)) for x in (mean, f)
                                          for i in range(n)]), "velocity")  # [w (with f̂), w of the newest reading]
    if n <= COMBINED_MAX_DOFS:
        stage = _combined_stage(add, b, s, dt)
    else:
        stage = _staged_stage(add, b, s, dt)
    # the memory (r and the reading, held a step): an abstract hold, latched by an unrestricted update
    # as the plant's step is (a discrete update would be computed after the step, from the new state)
    latch = add(BusCreator(), "memory_in")
    for name in MEMORY:
        latch.DeclareVectorInputPort(name, n)
    held = add(ZeroOrderHold(dt, AbstractValue.Make(_memory_value(np.zeros(n), np.zeros(n)))), "memory")
    memory = add(BusSelector(), "memory_out")
    for name in MEMORY:
        memory.DeclareVectorOutputPort(name, n)
    b.Connect(latch.get_output_port(), held.get_input_port())
    b.Connect(held.get_output_port(), memory.get_input_port())
    terms = parts = None
    if not split_parameters:
        terms = add(Demultiplexer(list(parameter_parts(n))), "terms")  # [c, G], ℓ, [h, m, ρ, ν]
    to_velocity = add(Multiplexer([n, n, n + n * n]), "velocity_in")
    new_reference = add(Demultiplexer([n, 2 * n]), "desired_out")

    # the law's f̂: the mean of this step's reading and the last one's (module doc)
    b.Connect(memory.get_output_port(1), to_velocity.get_input_port(1))
    b.Connect(to_velocity.get_output_port(), velocity.get_input_port())
    b.Connect(memory.get_output_port(0), stage.reference)
    b.Connect(velocity.get_output_port(), stage.velocities)
    if terms is not None:
        for i, port in enumerate((to_velocity.get_input_port(2), stage.lead, stage.terms)):
            b.Connect(terms.get_output_port(i), port)
    else:
        parts = (to_velocity.get_input_port(2), stage.lead, stage.terms)
    b.Connect(stage.output, new_reference.get_input_port())
    b.Connect(new_reference.get_output_port(0), latch.get_input_port(0))
    return LawPorts(configuration=stage.configuration,
                    reading=(to_velocity.get_input_port(0), latch.get_input_port(1)),
                    parameters=None if terms is None else terms.get_input_port(),
                    desired_state=new_reference.get_output_port(1),
                    reference=memory.get_output_port(0), memory=held, parameter_parts=parts)


def law_diagram(scales: np.ndarray, dt: float, split_parameters: bool = False) -> Diagram:
    """The law (module doc) for dofs of scales ``scales`` (n,) at period ``dt`` (s), as a diagram of its own.

    Inputs: ``configuration`` (n, the measured pose ``q``), ``reading`` (n, the F/T reading, scaled),
    ``parameters`` (:func:`parameter_size`; with ``split_parameters`` its three parts instead, each an input named
    as in :data:`PARAMETER_PARTS`, as a trial connects them). Outputs: ``desired_state`` (2n, ``[q_d, v_d]``) and
    ``reference`` (n, ``r``, held since the last step). The reference and the last reading are held
    by the subsystem ``memory`` (a ``ZeroOrderHold`` of a bus, abstract state): start them with
    :func:`set_reference`. A trial adds the law's systems to its own diagram instead (:func:`add_law`).
    """
    b = DiagramBuilder()
    law = add_law(b, scales, dt, split_parameters=split_parameters)
    if split_parameters:
        for name, port in zip(PARAMETER_PARTS, law.parameter_parts):
            b.ExportInput(port, name)
    else:
        b.ExportInput(law.parameters, "parameters")
    for name in ("reading", "configuration"):
        first, *rest = getattr(law, name)
        b.ExportInput(first, name)
        for port in rest:
            b.ConnectInput(name, port)
    b.ExportOutput(law.desired_state, "desired_state")
    b.ExportOutput(law.reference, "reference")
    diagram = b.Build()
    diagram.set_name("law")
    return diagram


def _memory_value(r: np.ndarray, reading: np.ndarray) -> BusValue:
    bus = BusValue()
    for name, v in zip(MEMORY, (r, reading)):
        bus.Set(name, AbstractValue.Make(BasicVector(np.asarray(v, float))))
    return bus


def set_reference(law: Diagram, law_context, r: np.ndarray) -> None:
    """Start the law (:func:`law_diagram`) at the reference ``r`` (n,), with no last reading (zero), in its context."""
    held = law.GetSubsystemByName("memory")
    context = law.GetMutableSubsystemContext(held, law_context)
    context.get_mutable_abstract_state(0).set_value(_memory_value(r, np.zeros(len(r))))


def start_memory(law: LawPorts, root_context, r: np.ndarray) -> None:
    """Start the law of :func:`add_law` at the reference ``r`` (n,), with no last reading (zero), in the root
    context of the diagram holding it."""
    context = law.memory.GetMyMutableContextFromRoot(root_context)
    context.get_mutable_abstract_state(0).set_value(_memory_value(r, np.zeros(len(r))))


def evaluate(scales: np.ndarray, dt: float, parameters: np.ndarray, r: np.ndarray, q: np.ndarray,
             f: np.ndarray, f_last: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The law once, in numpy (the formulas of the module doc): ``(r', [q_d, v_d])``; for tests."""
    s = np.asarray(scales, float)
    n = len(s)
    p = np.asarray(parameters, float)
    c, G, lead = p[:n], p[n:n + n * n].reshape(n, n), p[n + n * n]
    h, m, rho, nu = p[n + n * n + 1:].reshape(4, n)
    w, w0 = c + G @ (0.5 * (f + f_last)), c + G @ f
    e = (r + w * dt - q) * s
    norm = float(np.sqrt(e @ e))
    delta = (lead / norm if norm > lead else 1.0) * e / s
    return q + delta, np.concatenate([h + m * q + rho * delta, nu * w0])
