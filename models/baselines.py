"""What a user without pfplan does: the ``position`` and ``spiral`` baselines of ``pfplan compare``.

* ``position`` (:func:`run_position`): position control alone, straight to the nominal goal
  configuration, no force feedback; it stops on arrival or when blocked.
* ``spiral`` (:func:`run_spiral`): guarded descent along the insertion, an Archimedean spiral
  search in the plane normal to it under a pressing force, then the insertion (the
  industrial practice; the phases and ``control.spiral`` in :mod:`pfplan.spiral`). It runs
  on the hybrid force/velocity controller.

Both run on the trial's draw (offset, sensor error, start, push) like the planner's modes,
and succeed when the simulator's true contacts at the end touch every goal part: there is
no executor to recognise the goal, so ``goal not confirmed`` cannot happen to them.

What they need of the task (:class:`BaselineTarget`: the nominal goal configuration and the
insertion direction) comes from the planner's analysis when there is one, else from the task's
geometry (:mod:`pfplan.nominal`), so they also run on tasks the planner cannot analyse yet (six
dofs): every function here takes an :class:`~pfplan.pipeline.Analysis`, a
:class:`~pfplan.spec.Task` or a :class:`BaselineTarget`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pfplan.arrays import norm  # np.linalg.norm of a vector, the same bits, without numpy's dispatch

from controllers.command import Command
from controllers.base import PERIOD
from models.trial import TrialLog, run_trial
from pfplan.dofs import ROTATIONAL
from pfplan.errors import PfplanError
from pfplan.goals import region_holds
from pfplan.outcomes import Outcome
from pfplan.geometry import dof_scales
from pfplan.pipeline import Analysis
from pfplan.spec import Task
from pfplan.spiral import plane_basis, spiral_offset, spiral_step
from pfplan.stillness import StillWatch
from pfplan.trials import BASELINES, PUSH_DURATION, TrialDraw


def goal_configuration(an: Analysis) -> np.ndarray:
    """A nominal configuration of the goal: the centre of the goal hypotheses' samples."""
    goal = set(an.task.goal.contacts)
    pts = [h.points for h in an.cs.hypotheses if h.surfaces and goal <= h.parts and region_holds(an.task, h.points)]
    if not pts:
        raise PfplanError("no sampled configuration touches all goal parts")
    best = min(pts, key=len)  # the most specific hypothesis (a formation has few points)
    return best.mean(axis=0)


def translational_mask(an: "Analysis | BaselineTarget") -> np.ndarray:
    """Which of the task's dofs are translations, shape (n,) bool."""
    return np.array([d not in ROTATIONAL for d in an.task.dofs])


def insertion_direction(an: Analysis) -> np.ndarray:
    """The unit insertion direction (scaled): ``control.spiral.direction``, else minus the mean
    outward normal of the C-surfaces of the goal's parts; in either case projected on the
    translational dofs (the rotational ones are held compliant, :class:`SpiralPolicy`)."""
    given = an.task.control.spiral.direction
    if given is not None:
        e = np.asarray(given, float)
    else:
        goal = set(an.task.goal.contacts)
        normals = [s.normal for s in an.cs.surfaces
                   if (s.part_name in goal or not goal) and region_holds(an.task, s.points)]
        if not normals:
            raise PfplanError("no C-surface of a goal part: give control.spiral.direction")
        e = -np.mean(np.asarray(normals, float), axis=0)
    e = np.where(translational_mask(an), e, 0.0)
    size = norm(e)
    if size < 1e-9:
        what = "control.spiral.direction has" if given is not None else "the goal parts' normals have"
        raise PfplanError(f"{what} no translational component: give control.spiral.direction along the "
                          "translational dofs")
    return e / size


@dataclass(frozen=True)
class BaselineTarget:
    """What the baselines need of a task."""

    task: Task
    scales: np.ndarray  #: (n,) dof units -> scaled coordinates
    goal: np.ndarray  #: (n,) a nominal goal configuration (dof units)
    insertion: np.ndarray  #: (n,) the unit insertion direction (scaled)

    @classmethod
    def of(cls, source: "Analysis | Task | BaselineTarget") -> "BaselineTarget":
        """From an analysis (:func:`goal_configuration`, :func:`insertion_direction`), or from a task's
        geometry alone (:func:`pfplan.nominal.nominal_goal`), or itself.

        Raises
        ------
        PfplanError
            No nominal goal or insertion direction can be found (the message says which to give).
        """
        if isinstance(source, BaselineTarget):
            return source
        if isinstance(source, Task):
            from pfplan.nominal import nominal_goal

            goal, e = nominal_goal(source)
            return cls(task=source, scales=dof_scales(source), goal=goal, insertion=e)
        return cls(task=source.task, scales=np.asarray(source.cs.scales, float), goal=goal_configuration(source),
                   insertion=insertion_direction(source))


#: the baselines' policies run at every plant step (their guarded moves and force thresholds react
#: within a step; at the executor's 10 ms the spiral lost one of 20 trials on each 6-dof task)
BASELINE_PERIOD = PERIOD


def _push(draw: TrialDraw):
    from models.scene import Push

    if draw.push_newtons <= 0:
        return None
    return Push(newtons=draw.push_newtons, start=draw.push_time, duration=PUSH_DURATION,
                direction_W=draw.push_direction_W)


def _simulate(an: "Analysis | BaselineTarget", policy, mode: str, draw: TrialDraw) -> TrialLog:
    return run_trial(an.task, policy, mode, draw.q0, offset_W=draw.offset_W, X_WE=draw.X_WE, ft_bias=draw.ft_bias,
                     ft_noise_std=draw.ft_noise_std, rng=draw.noise_rng(), push=_push(draw),
                     policy_period=BASELINE_PERIOD)


def _record(an: "Analysis | BaselineTarget", draw: TrialDraw, log: TrialLog, outcome) -> dict:
    ok = (log.fault is None and set(an.task.goal.contacts) <= set(log.contacts)
          and len(log.q) > 0 and region_holds(an.task, log.q[-1], log.offset_W))
    if ok:
        reason = None
    elif log.fault is not None:
        reason = log.fault.split(" at t = ")[0]
    elif outcome in (None, Outcome.ARRIVED):
        reason = Outcome.TIMEOUT if outcome is None else Outcome.GOAL_NOT_TOUCHED
    else:
        reason = outcome
    rec = {"trial": draw.index, "success": ok, "reason": reason, "time": log.sim_time,
           "peak_force": log.peak_force, "replans": 0, "sim_time": log.sim_time, "wall_time": log.wall_time,
           "contacts": log.contacts, "offset": draw.offset.tolist(), "start": draw.q0.tolist(),
           "outcome": None if outcome is None else str(outcome)}
    if log.fault is not None:
        rec["fault"] = log.fault
    return rec


def run_position(an: "Analysis | Task | BaselineTarget", draw: TrialDraw, tol: float = 1e-4) -> dict:
    """Position control alone: move straight to the nominal goal configuration, then stop.

    It stops on arrival (within ``tol``) or when blocked for ``control.jam_time``; it
    succeeds when the true contacts then touch every goal part (else ``goal not touched``).
    """
    an = BaselineTarget.of(an)
    c = an.task.control
    target = an.goal
    scales = an.scales
    still = StillWatch(tol=tol, duration=c.jam_time, since=0.0, q=np.asarray(draw.q0, float))

    def policy(t, q, f):
        d = (target - q) * scales
        size = norm(d)
        if size <= tol:
            return Command.stop(state="position", outcome=Outcome.ARRIVED)
        if still.update(t, q):  # blocked short of the target: position control is done
            return Command.stop(state="position", outcome=Outcome.STALLED)
        return Command.stiffness(d, c.stiffness, min(c.lead, size), state="position")

    log = _simulate(an, policy, "stiffness", draw)
    rec = _record(an, draw, log, log.outcome)
    if not rec["success"] and rec["reason"] in (Outcome.STALLED, Outcome.TIMEOUT):
        rec["reason"] = Outcome.GOAL_NOT_TOUCHED
    return rec


class SpiralPolicy:
    """The spiral search as a ``policy(t, q, f) -> Command`` on the hybrid controller (scaled units).

    Phases: ``approach``, ``descend``, ``search``, ``insert`` (:mod:`pfplan.spiral`). Mutable:
    one policy per trial.

    With rotational dofs (e.g. x y rz) the insertion direction and the search plane lie among
    the translational dofs only: the spiral never turns the part. The rotational dofs are held
    **compliant** in every phase: their velocity is ``A·f̂_rot`` (``A`` the task's
    ``control.admittance``, ``f̂_rot`` the measured generalized torques, scaled), so a part
    pressed on a rim or a wall turns to fit it, as a remote-centre-compliance wrist would; held
    rigidly at the start orientation, an orientation error of the hole near the clearance
    angle wedges the part in the hole's mouth. Without contact the torques are zero and the
    part keeps its start orientation. On a task without rotations nothing changes.
    """

    GAIN = 20.0  #: 1/s, lateral tracking of the spiral path and of the approach point
    TOL = 1e-4  #: m, arrival at the approach point

    def __init__(self, an: "Analysis | Task | BaselineTarget", q0: np.ndarray):
        an = BaselineTarget.of(an)
        task = an.task
        self.c, self.p = task.control, task.control.spiral
        self.scales = np.asarray(an.scales, float)
        self.trans = translational_mask(an)
        e = np.where(self.trans, np.asarray(an.insertion, float), 0.0)
        size = norm(e)
        if size < 1e-9:
            raise PfplanError("the insertion direction has no translational component: give "
                              "control.spiral.direction along the translational dofs")
        self.e = e / size
        self.basis = _embedded_plane_basis(self.e, self.trans)
        goal = an.goal * self.scales
        U = np.asarray(task.uncertainty.position, float) * self.scales
        self.goal_depth = float(goal @ self.e)
        # a true contact at the goal depth reads within U (along e) of the nominal one, plus compliance
        self.depth_tol = float(np.abs(U) @ np.abs(self.e)) + self.p.drop
        self.max_radius = self.p.radius * float(norm(self.basis @ np.abs(U)))
        q0s = np.asarray(q0, float) * self.scales
        self.approach = goal + self.e * float((q0s - goal) @ self.e)
        self.phase = "approach"
        self.theta = 0.0
        self.centre = None
        self.contact_depth = 0.0
        self.t_last = None
        self.still = StillWatch(tol=self.TOL, duration=self.c.jam_time)

    def _velocity(self, v: np.ndarray, force: bool, f: np.ndarray | None = None) -> Command:
        if f is not None and not self.trans.all():  # the rotational dofs comply with the measured torque
            v = np.where(self.trans, v, self.c.admittance * f)
        speed = float(norm(v))
        direction = v / speed if speed > 1e-12 else self.basis[0]
        normal = [(-self.e).tolist()] if force else []
        return Command.hybrid(normal, self.p.force if force else 0.0, direction, speed, state=self.phase)

    def _lateral(self, v: np.ndarray) -> np.ndarray:
        return self.basis.T @ (self.basis @ v)

    def __call__(self, t: float, q: np.ndarray, f: np.ndarray) -> Command:
        dt = 0.0 if self.t_last is None else t - self.t_last
        self.t_last = t
        qs = np.asarray(q, float) * self.scales
        f = np.asarray(f, float)
        push = float(f @ -self.e)  # the force against the insertion
        depth = float(qs @ self.e)
        at_goal_depth = depth >= self.goal_depth - self.depth_tol
        if self.phase == "approach":
            err = np.where(self.trans, self.approach - qs, 0.0)  # the turn is not position-controlled
            off = norm(err)
            if off <= self.TOL or norm(f) >= self.p.contact_force:
                self.phase = "descend"
            else:
                v = err / off * min(self.c.speed, self.GAIN * off)
                return self._velocity(v, force=False, f=f)
        if self.phase in ("descend", "insert"):
            if push >= self.p.contact_force:
                if at_goal_depth:
                    return Command.stop(state=self.phase, outcome=Outcome.ARRIVED)
                self.phase, self.contact_depth = "search", depth
                if self.centre is None:
                    self.centre = self._lateral(qs)
            else:
                comply = self.c.admittance * self._lateral(f) if self.phase == "insert" else 0.0
                if self.phase == "insert" and self.still.update(t, qs):
                    return Command.stop(state=self.phase, outcome=Outcome.STALLED)
                return self._velocity(self.p.descent_speed * self.e + comply, force=False, f=f)
        # search: press along the insertion, follow the spiral across it
        if depth - self.contact_depth >= self.p.drop or norm(self._lateral(f)) >= self.p.lateral_force:
            self.phase = "insert"
            self.still.reset()
            return self._velocity(self.p.descent_speed * self.e, force=False, f=f)
        before = spiral_offset(self.theta, self.p.pitch, self.basis)
        self.theta = spiral_step(self.theta, self.p.pitch, self.p.speed, dt)
        if self.p.pitch * self.theta / (2 * np.pi) > self.max_radius:
            return Command.stop(state=self.phase, outcome=Outcome.SEARCH_FAILED)
        target = self.centre + spiral_offset(self.theta, self.p.pitch, self.basis)
        feed = (target - self.centre - before) / dt if dt > 0 else 0.0
        return self._velocity(feed + self.GAIN * self._lateral(target - qs), force=True, f=f)


def _embedded_plane_basis(e: np.ndarray, trans: np.ndarray) -> np.ndarray:
    """The plane normal to ``e`` among the translational dofs ``trans``, as vectors of all dofs
    (zero along the rotational ones), shape (k - 1, n) for k translations."""
    sub = plane_basis(e[trans])
    basis = np.zeros((len(sub), len(e)))
    basis[:, trans] = sub
    return basis


def run_spiral(an: "Analysis | Task | BaselineTarget", draw: TrialDraw) -> dict:
    """One trial of the spiral-search baseline (:class:`SpiralPolicy`) on the hybrid controller."""
    an = BaselineTarget.of(an)
    policy = SpiralPolicy(an, draw.q0)
    log = _simulate(an, policy, "hybrid", draw)
    rec = _record(an, draw, log, log.outcome)
    rec["phase"] = policy.phase
    return rec


def run_baseline_trial(an: "Analysis | Task | BaselineTarget", mode: str, draw: TrialDraw) -> dict:
    """One trial of the baseline ``mode`` (one of :data:`BASELINES`)."""
    if mode == "position":
        return run_position(an, draw)
    if mode == "spiral":
        return run_spiral(an, draw)
    raise ValueError(f"mode: expected one of {', '.join(BASELINES)}, got {mode!r}")
