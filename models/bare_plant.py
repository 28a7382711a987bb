"""The bare plant of a trial: its Drake scene alone, the servos fed recorded desired states.

The benchmarks' baseline for the real-time factor (issue 11): a zero-order-hold trajectory source
drives the scene's ``desired_state`` input, so no Python runs during the simulation.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from models.scene import TIME_STEP, build_scene


def run_bare_plant(task, mode: str, draw, desired: list) -> tuple[float, float, np.ndarray]:
    """Wall and CPU seconds of the trial's scene alone over ``len(desired)`` plant steps, its servos
    fed ``desired`` (one desired state per step), and its last pose (task dofs)."""
    scene = build_scene(task, offset_W=draw.offset_W, X_WE=draw.X_WE, mode=mode)
    builder = DiagramBuilder()
    plant = builder.AddSystem(scene.diagram)
    times = TIME_STEP * np.arange(len(desired) + 1)
    held = PiecewisePolynomial.ZeroOrderHold(times, np.column_stack(desired + [desired[-1]]))
    source = builder.AddSystem(TrajectorySource(held))
    builder.Connect(source.get_output_port(), plant.GetInputPort("desired_state"))
    sim = Simulator(builder.Build())
    ctx = sim.get_mutable_context()
    scene.set_configuration(ctx, draw.q0)
    sim.Initialize()
    wall0, cpu0 = time.perf_counter(), time.process_time()
    sim.AdvanceTo(len(desired) * TIME_STEP)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    return wall, cpu, plant.GetOutputPort("configuration").Eval(plant.GetMyContextFromRoot(ctx)).copy()


def best_against_bare(repeat: int, run, task, mode: str, draw, desired: list) -> dict:
    """Run the trial (``run()`` returns ``(result, log)``, the log with ``wall_time``, ``cpu_time``
    and ``q``) and its bare plant ``repeat`` times, interleaved; the best (least) wall and CPU seconds of
    each, the last result and log, and whether the bare plant ended on the run's last pose bit for bit."""
    walls, cpus, bare_walls, bare_cpus = [], [], [], []
    for _ in range(repeat):
        result, log = run()
        walls.append(log.wall_time)
        cpus.append(log.cpu_time)
        wall, cpu, q_end = run_bare_plant(task, mode, draw, desired)
        bare_walls.append(wall)
        bare_cpus.append(cpu)
    return {"result": result, "log": log, "run_wall": min(walls), "run_cpu": min(cpus),
            "bare_wall": min(bare_walls), "bare_cpu": min(bare_cpus),
            "exact": bool(np.array_equal(q_end, log.q[-1]))}
