"""The plan file's schema: a JSON document checked field by field into a :class:`~pfplan.plan_model.Plan`.

:func:`plan_from_document` is the one place a plan document from disk is checked; a
problem is a :class:`~pfplan.plan_model.MalformedPlan` whose message names the key
(``solution.operators.aO.specs.hybrid.speed: missing or malformed``). Values are kept as
JSON gave them (a plan read and written again is the same bytes).
"""

from __future__ import annotations

from dataclasses import fields
from types import MappingProxyType
from typing import Any

import numpy as np

from pfplan.plan_model import (LOOP_KINDS, SPEC_TYPES, ControlSpecs, MalformedPlan, Plan, PlanFormation, PlanLoop,
                               PlanOperator, PlanSolution, PlanState, PlanSurface, PlanUncertainty)


def _is_vectors(value, n: int, rows: bool = False) -> bool:
    """Whether ``value`` is n finite numbers (``rows``: a list of such, possibly empty)."""
    try:
        a = np.asarray(value, float)
    except (TypeError, ValueError):
        return False
    if isinstance(value, (str, bytes, dict)) or (rows and isinstance(value, list) and not value):
        return rows and isinstance(value, list)
    shape_ok = (a.ndim == 2 and a.shape[1] == n) if rows else a.shape == (n,)
    return bool(shape_ok and np.all(np.isfinite(a)))


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and bool(np.isfinite(value))


def _is_positive(value) -> bool:
    return _is_number(value) and value > 0


def _is_texts(value) -> bool:
    return isinstance(value, list) and all(isinstance(x, str) for x in value)


def _need(ok: bool, where: str, what: str = "missing or malformed") -> None:
    if not ok:
        raise MalformedPlan(f"{where}: {what}")


def _mapping(value, where: str) -> dict:
    _need(isinstance(value, dict), where, "expected a mapping")
    return value


def _vector(value, n: int, where: str) -> tuple:
    _need(_is_vectors(value, n), where, f"expected {n} finite numbers")
    return tuple(value)


def _texts(value, where: str) -> tuple[str, ...]:
    _need(_is_texts(value), where, "expected a list of names")
    return tuple(value)


def _pairs(value, where: str) -> tuple[tuple[str, str], ...]:
    _need(isinstance(value, list) and all(_is_texts(e) and len(e) == 2 for e in value), where,
          "expected a list of pairs of state names")
    return tuple(tuple(e) for e in value)


def _arcs(value, where: str) -> tuple | None:
    if value is None:
        return None
    _need(_is_vectors(value, 2, rows=True), where, "expected a list of arcs [from, to] in degrees")
    return tuple(tuple(a) for a in value)


#: what each control mode's spec holds: key -> check(value, n)
_SPEC_CHECKS = {
    "direction": lambda v, n: _is_vectors(v, n), "velocity_direction": lambda v, n: _is_vectors(v, n),
    "force_basis": lambda v, n: _is_vectors(v, n, rows=True),
}


def _specs(value, n: int, where: str) -> ControlSpecs:
    _need(isinstance(value, dict), f"{where}.specs", "expected a mapping of damping, stiffness and hybrid specs")
    specs = {}
    for mode, kind in SPEC_TYPES.items():
        spec = value.get(mode)
        _need(isinstance(spec, dict), f"{where}.specs.{mode}", "missing")
        for f in fields(kind):
            ok = _SPEC_CHECKS.get(f.name, lambda v, n: _is_positive(v))
            _need(ok(spec.get(f.name), n), f"{where}.specs.{mode}.{f.name}")
        specs[mode] = spec
    return ControlSpecs.from_dict(specs)


def _operator(op, n: int, where: str, with_specs: bool) -> PlanOperator:
    if not isinstance(op, dict):
        raise MalformedPlan(f"{where} is not a mapping")
    central = _vector(op.get("central"), n, f"{where}.central")
    _need(_is_vectors(op.get("directions"), n, rows=True), f"{where}.directions",
          f"expected a list of directions of {n} finite numbers")
    specs = _specs(op.get("specs"), n, where) if with_specs else None
    _need(_is_number(op.get("margin_deg")), f"{where}.margin_deg", "expected a number")
    return PlanOperator(directions=tuple(tuple(d) for d in op["directions"]), central=central,
                        margin_deg=op["margin_deg"], arcs_deg=_arcs(op.get("arcs_deg"), f"{where}.arcs_deg"),
                        specs=specs)


def _loop(lp) -> PlanLoop:
    ok = (isinstance(lp, dict) and lp.get("kind") in LOOP_KINDS and _is_texts(lp.get("states"))
          and _is_texts(lp.get("component") or []) and isinstance(lp.get("reason") or "", str))
    _need(ok, "solution.loops", "expected entries with kind (repetitive or pseudo) and a list of states")
    return PlanLoop(states=tuple(lp["states"]), kind=lp["kind"], component=tuple(lp.get("component") or ()),
                    reason=lp.get("reason") or None)


def _solution(doc: dict, n: int) -> PlanSolution:
    sol = doc.get("solution")
    if not isinstance(sol, dict) or not isinstance(sol.get("operators"), dict):
        raise MalformedPlan("no solution.operators mapping")
    operators = MappingProxyType({name: _operator(op, n, f"solution.operators.{name}", with_specs=True)
                                  for name, op in sol["operators"].items()})
    loops = sol.get("loops", [])
    _need(isinstance(loops, list), "solution.loops", "expected a list")
    common = sol.get("common")
    return PlanSolution(states=_texts(sol.get("states"), "solution.states"),
                        goals=_texts(sol.get("goals"), "solution.goals"),
                        transitions=_pairs(sol.get("transitions"), "solution.transitions"),
                        operators=operators, loops=tuple(_loop(lp) for lp in loops),
                        common=None if common is None else _operator(common, n, "solution.common", with_specs=False))


def _surface(letter: str, s: Any, n: int) -> PlanSurface:
    where = f"surfaces.{letter}"
    s = _mapping(s, where)
    _need(isinstance(s.get("part"), str), f"{where}.part")
    samples = s.get("samples")
    _need(isinstance(samples, int) and not isinstance(samples, bool), f"{where}.samples")
    return PlanSurface(letter=letter, part=s["part"], normal=_vector(s.get("normal"), n, f"{where}.normal"),
                       samples=samples)


def _formation(name: str, f: Any, n: int) -> PlanFormation:
    where = f"formations.{name}"
    f = _mapping(f, where)
    _need(f.get("kind") in ("convex", "concave"), f"{where}.kind", "expected convex or concave")
    return PlanFormation(name=name, surfaces=_texts(f.get("surfaces"), f"{where}.surfaces"), kind=f["kind"],
                         point=_vector(f.get("point"), n, f"{where}.point"))


def _state(k: int, s: Any) -> PlanState:
    where = f"states[{k}]"
    s = _mapping(s, where)
    for key in ("name", "sp"):
        _need(isinstance(s.get(key), str), f"{where}.{key}")
    for key in ("null_force", "goal"):
        _need(isinstance(s.get(key), bool), f"{where}.{key}", "expected true or false")
    return PlanState(name=s["name"], sp=s["sp"], hypotheses=_texts(s.get("hypotheses"), f"{where}.hypotheses"),
                     null_force=s["null_force"], goal=s["goal"],
                     force_arcs_deg=_arcs(s.get("force_arcs_deg"), f"{where}.force_arcs_deg"))


def plan_from_document(doc: dict, n: int) -> Plan:
    """The plan of a JSON document for a task of ``n`` dofs.

    Raises
    ------
    MalformedPlan
        A field is missing or malformed; the message names the first such key.
    """
    solution = _solution(doc, n)
    for key in ("task_file", "task_sha256"):
        _need(doc.get(key) is None or isinstance(doc[key], str), key, "expected a string or null")
    seed = doc.get("seed")
    _need(isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0, "seed", "expected an integer >= 0")
    _need(_is_positive(doc.get("scale_length")), "scale_length", "expected a positive number")
    res = doc.get("resolution")
    if n == 6:  # the six-dof method's grid has its own cell (pfplan.on_demand.six_dof.CELL_IN_U)
        from pfplan.on_demand.six_dof import CELL_IN_U

        _need(_is_positive(res) and (res <= 1 or res == CELL_IN_U), "resolution",
              f"expected a number in (0, 1] or {CELL_IN_U} (six dofs)")
    else:
        _need(_is_positive(res) and res <= 1, "resolution", "expected a number in (0, 1]")
    u = _mapping(doc.get("uncertainty"), "uncertainty")
    for key in ("force_magnitude", "force_angle"):
        _need(_is_positive(u.get(key)), f"uncertainty.{key}", "expected a positive number")
    states = doc.get("states")
    _need(isinstance(states, list), "states", "expected a list")
    method = doc.get("method")
    _need(method is None or method in ("dense", "on-demand"), "method", "expected dense or on-demand")
    explored = doc.get("explored")
    _need(explored is None or (isinstance(explored, dict) and all(isinstance(k, str) and isinstance(v, int)
                                                                  and not isinstance(v, bool)
                                                                  for k, v in explored.items())),
          "explored", "expected a mapping of names to integers")
    return Plan(
        task=doc["task"], task_file=doc.get("task_file"), task_sha256=doc.get("task_sha256"), seed=seed,
        dofs=_texts(doc.get("dofs"), "dofs"), scale_length=doc["scale_length"],
        uncertainty=PlanUncertainty(position=_vector(u.get("position"), n, "uncertainty.position"),
                                    force_magnitude=u["force_magnitude"], force_angle=u["force_angle"]),
        resolution=res,
        surfaces=tuple(_surface(k, s, n) for k, s in _mapping(doc.get("surfaces"), "surfaces").items()),
        formations=tuple(_formation(k, f, n) for k, f in _mapping(doc.get("formations"), "formations").items()),
        states=tuple(_state(k, s) for k, s in enumerate(states)),
        cgraph=_pairs(doc.get("cgraph"), "cgraph"), initial=_texts(doc.get("initial"), "initial"),
        solution=solution, method=method, explored=explored)
