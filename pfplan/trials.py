"""Monte Carlo trials (DESIGN.md §7): what each trial draws, and how results are summed up.

Pure: the draws come from ``numpy.random.default_rng([seed, index])``, so a trial is
reproducible on its own and the same seed gives the same set of trials.

A trial draws
* the true environment offset, uniform inside ``±U`` per dof, rotational dofs included, or
  ``±k·U`` to test readings beyond the declared bounds (``simulate --offset-scale k``). The
  environment is displaced rigidly by it (:func:`environment_pose`): turned by the rotational
  offsets about the centre ``c`` of the translational workspace (:func:`rotation_centre`),
  then shifted by the translational ones. The measured configuration is the hand's; the true
  configuration is the part's pose relative to the displaced environment
  (:func:`true_configuration`), so ``q̂ − q_true`` equals the drawn offset exactly for the
  rotations when the task has one rotational dof (to second order in the angles with several:
  turns about different axes do not commute), and for the translations where the part frame's
  origin sits at ``c`` (shifted);
  elsewhere the translational error differs from it by at most ``|φ|·r`` (``φ`` the rotation
  offset, ``r`` the distance of the part frame's origin from ``c``). The workspace centre makes
  ``r`` smallest in the worst case over the configurations the planner partitions;
  translational-only tasks draw exactly as before;
* an F/T bias, uniform in a ball of radius ``BIAS_FRACTION * U_M``, and white noise of
  standard deviation ``NOISE_FRACTION * U_M`` per component and sample, so that a zero
  force still reads below ``U_M`` and a contact force of the commanded size (``s/A``) is
  seen within ``U_phi`` of its true direction;
* the start, uniform inside ``start.configuration ± start.spread``;
* a push (``simulate --push N``): its start time, uniform in :data:`PUSH_WINDOW`, and its
  direction, uniform on the unit circle or sphere of the task's translational dofs
  (world frame). These come after the draws above, so adding them changed none of those.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pfplan.dofs import present_axes, translation_W
from pfplan.kinematics import full_configuration, pose_from_q, rot_rpy
from pfplan.spec import ALL_DOFS, Task

#: the modes ``pfplan compare`` runs besides the planner's (spec.MODES): what a user without pfplan does
BASELINES = ("position", "spiral")
#: ``format`` of the results documents of ``simulate --json`` and ``compare --json``
RESULTS_FORMAT = "pfplan.results/1"
#: the ``format`` of a ``compare --json`` document
COMPARE_FORMAT = "pfplan.compare/1"
BIAS_FRACTION = 0.4
NOISE_FRACTION = 0.05
#: a push starts at a time uniform in this window (simulated s)
PUSH_WINDOW = (0.2, 3.0)
#: and lasts this long (s)
PUSH_DURATION = 0.05


@dataclass(frozen=True)
class TrialDraw:
    index: int
    q0: np.ndarray  #: (n,) start configuration (dof units)
    offset: np.ndarray  #: (n,) true environment offset in dof units (m, rad)
    offset_W: np.ndarray  #: (3,) its translational part, as a world translation (m)
    ft_bias: np.ndarray  #: (n,) F/T bias (scaled N)
    ft_noise_std: float  #: F/T noise standard deviation (N)
    push_newtons: float = 0.0  #: magnitude of the push pulse (N); 0: no push
    push_time: float = 0.0  #: when the push starts (simulated s)
    push_direction_W: np.ndarray = field(default_factory=lambda: np.zeros(3))  #: (3,) unit, world frame
    #: (4, 4) the environment's true pose (:func:`environment_pose`) when the task has a
    #: rotational dof; None: the translation ``offset_W`` alone
    X_WE: np.ndarray | None = None
    seed: int = 0  #: the run's seed (:func:`draw_trial`)

    def noise_rng(self) -> np.random.Generator:
        """The source of the trial's F/T noise seed: ``default_rng([seed, index, 7])``, so that the
        noise, like every other draw, changes with the run's seed and is the same whatever the jobs."""
        return np.random.default_rng([self.seed, self.index, 7])


def draw_trial(task: Task, seed: int, index: int, push: float = 0.0, offset_scale: float = 1.0) -> TrialDraw:
    """The random quantities of trial ``index`` of a run with ``seed``.

    ``push`` (N) is the size of its pulse; ``offset_scale`` k draws the environment offset in
    ``±k·U`` instead of ``±U`` (k > 1: the true pose lies beyond the declared uncertainty; the
    same random numbers, scaled, so k = 1 gives the usual draws).
    """
    rng = np.random.default_rng([seed, index])
    n = task.n
    U = np.asarray(task.uncertainty.position) * float(offset_scale)
    offset = rng.uniform(-U, U)
    offset_W = translation_W(task.dofs, offset)
    um = task.uncertainty.force_magnitude
    b = rng.normal(size=n)
    b *= BIAS_FRACTION * um * rng.uniform() ** (1 / n) / np.linalg.norm(b)
    spread = np.asarray(task.start.spread)
    q0 = np.asarray(task.start.configuration) + rng.uniform(-spread, spread)
    push_time = float(rng.uniform(*PUSH_WINDOW))
    axes = present_axes(task.dofs)
    u = np.zeros(3)
    if axes:
        v = rng.normal(size=len(axes))
        u[axes] = v / np.linalg.norm(v)
    return TrialDraw(index=index, q0=q0, offset=offset, offset_W=offset_W, ft_bias=b,
                     ft_noise_std=NOISE_FRACTION * um, push_newtons=float(push), push_time=push_time,
                     push_direction_W=u,
                     X_WE=environment_pose(task, offset) if any(task.rotational) else None, seed=int(seed))


def rotation_centre(task: Task) -> np.ndarray:
    """The point (world, m; shape (3,)) the environment turns about in a trial: the centre of the
    task's translational workspace (0 along the axes with no translational dof)."""
    centre = np.array([0.5 * (lo + hi) for lo, hi in task.workspace])
    return translation_W(task.dofs, centre)


def environment_pose(task: Task, offset) -> np.ndarray:
    """The true pose ``X_WE`` (4, 4) of the environment displaced by a dof ``offset`` (n,).

    The environment turns by the offset's rotations (roll-pitch-yaw, as a configuration,
    DESIGN.md §2) about :func:`rotation_centre` ``c``, then shifts by its translations ``t``:
    ``X_WE = [R, t + c − R c]``. With no rotational dof it is the translation ``t`` alone.

    >>> from pfplan.spec import task_from_dict
    >>> task = task_from_dict({"name": "t", "dofs": ["x", "y"],
    ...     "moving": {"name": "m", "shape": "box", "size": [0.01, 0.01, 0.01]},
    ...     "environment": [{"name": "e", "shape": "box", "size": [0.1, 0.01, 0.01], "position": [0, -0.01, 0]}],
    ...     "start": {"configuration": [0.0, 0.01]}, "goal": {"contacts": ["e"]},
    ...     "uncertainty": {"position": [0.001, 0.001], "force_magnitude": 0.5, "force_angle": 0.1}})
    >>> environment_pose(task, [0.001, -0.002])[:3, 3].tolist()
    [0.001, -0.002, 0.0]
    """
    offset = np.asarray(offset, dtype=float).reshape(task.n)
    X = np.eye(4)
    X[:3, 3] = translation_W(task.dofs, offset)
    if not any(task.rotational):
        return X
    c = rotation_centre(task)
    R = rot_rpy(*full_configuration(task.dofs, offset)[3:])
    X[:3, :3] = R
    X[:3, 3] += c - R @ c
    return X


def configuration_of_pose(dofs: tuple[str, ...], X: np.ndarray) -> np.ndarray:
    """The configuration ``q`` (n,) of a pose ``X`` (4, 4) whose rotation the task's dofs can make.

    The inverse of :func:`pfplan.kinematics.pose_from_q` (roll-pitch-yaw ``Rz Ry Rx``, away from
    ``ry = ±90°``); components outside the task's dofs are dropped.
    """
    R = np.asarray(X, float)[:3, :3]
    ry = float(np.arcsin(np.clip(-R[2, 0], -1.0, 1.0)))
    rx = float(np.arctan2(R[2, 1], R[2, 2]))
    rz = float(np.arctan2(R[1, 0], R[0, 0]))
    full = dict(zip(ALL_DOFS, [*np.asarray(X, float)[:3, 3], rx, ry, rz]))
    return np.array([full[d] for d in dofs])


def true_configuration(task: Task, q_measured, X_WE: np.ndarray) -> np.ndarray:
    """The part's true configuration (n,) relative to an environment at ``X_WE``, when the hand
    measures ``q_measured``: the configuration of ``X_WE⁻¹ X_WM(q̂)``."""
    X_WM = pose_from_q(task.dofs, np.asarray(q_measured, float))
    return configuration_of_pose(task.dofs, np.linalg.solve(np.asarray(X_WE, float), X_WM))


def summarise(task: Task, mode: str, seed: int, records: list[dict]) -> dict:
    """The results document of a run (``pfplan simulate --json``).

    Each record has ``success`` (bool), ``reason`` (failure reason or None), ``time``
    (simulated seconds to the goal or to the end), ``peak_force`` (N), ``replans``,
    ``sim_time`` and ``wall_time``.
    """
    ok = [r for r in records if r["success"]]
    failures: dict[str, int] = {}
    for r in records:
        if not r["success"]:
            failures[r["reason"]] = failures.get(r["reason"], 0) + 1
    times = np.array([r["time"] for r in ok]) if ok else np.zeros(0)
    peaks = np.array([r["peak_force"] for r in records]) if records else np.zeros(0)
    sim = sum(r["sim_time"] for r in records)
    wall = sum(r["wall_time"] for r in records)
    return {
        "task": task.name,
        "mode": mode,
        "trials": len(records),
        "successes": len(ok),
        "success_rate": len(ok) / len(records) if records else 0.0,
        "failures": dict(sorted(failures.items())),
        "time_to_goal": {"mean": float(times.mean()) if len(times) else None,
                         "p95": float(np.percentile(times, 95)) if len(times) else None},
        "peak_force": {"mean": float(peaks.mean()) if len(peaks) else None,
                       "max": float(peaks.max()) if len(peaks) else None},
        "replans": int(sum(r["replans"] for r in records)),
        "realtime_factor": sim / wall if wall > 0 else None,
        "seed": seed,
        "runs": records,
    }


#: the fields of a results document that depend on the machine's speed, not on the run
WALL_CLOCK = ("realtime_factor", "wall_time")


def without_wall_clock(document):
    """A results document (or any part of one) without the :data:`WALL_CLOCK` fields, at every depth: what two
    runs of the same trials must agree on."""
    if isinstance(document, dict):
        return {k: without_wall_clock(v) for k, v in document.items() if k not in WALL_CLOCK}
    if isinstance(document, list):
        return [without_wall_clock(v) for v in document]
    return document

