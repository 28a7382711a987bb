"""Planner: the paper's SOLGraph and common operator, soundness, determinism."""

from __future__ import annotations

import numpy as np

from conftest import ROOT, analysis
from pfplan.pipeline import solve
from pfplan.plan_io import dumps, plan_document
from pfplan.goal_distance import goal_directions
from pfplan.planner import plan, soundness

FIG11_STATES = {"aO", "aA", "abO", "abA", "abB", "abAB"}
FIG11_TRANSITIONS = {("aO", "aA"), ("aO", "abO"), ("aA", "abA"), ("abO", "abA"), ("abO", "abB"), ("abO", "abAB"),
                     ("abA", "abAB"), ("abB", "abAB")}


def test_planning_from_aO_gives_the_papers_solgraph(corner):
    sol = solve(corner, "aO")
    assert set(sol.states) == FIG11_STATES
    assert set(sol.transitions) == FIG11_TRANSITIONS
    assert not sol.loops


def test_the_common_operator_points_into_the_corner_u_phi_from_both_walls(corner):
    sol = solve(corner, "aO")
    assert sol.common is not None
    dirs = corner.partition.dirs
    ang = dirs.angles_deg()
    u = np.degrees(corner.task.uncertainty.force_angle)
    sp = np.degrees(dirs.spacing)
    inside = ang[sol.common.mask]
    assert inside.min() >= 180 + u - sp and inside.max() <= 270 - u + sp
    must = (ang >= 180 + u + sp) & (ang <= 270 - u - sp)
    assert np.all(sol.common.mask[must])
    assert abs(np.degrees(np.arctan2(sol.common.central[1], sol.common.central[0])) % 360 - 225) <= sp


def test_every_shipped_task_has_a_sound_plan_from_its_start(shipped):
    sol = solve(shipped)
    assert soundness(shipped.space, sol) == []
    assert sol.goals
    for name, op in sol.operators.items():
        assert op.mask.any()
        assert not np.any(op.mask & shipped.space.bad(name))


def test_soundness_catches_a_broken_plan(corner):
    """The checker is not vacuous: drop an operator or add a jamming direction and it says so."""
    sol = solve(corner, "aO")
    del sol.operators["aA"]
    assert any("aA: no operator" in p for p in soundness(corner.space, sol))
    sol = solve(corner, "aO")
    jam = corner.model.jam["abA"]
    sol.operators["abA"].mask = sol.operators["abA"].mask | jam
    assert any("abA" in p for p in soundness(corner.space, sol))


def test_the_same_task_and_seed_give_a_byte_identical_plan_file(tmp_path):
    """Two processes with different hash seeds (set iteration order) write the same bytes."""
    import os
    import subprocess
    import sys

    path = str(ROOT / "tasks" / "peg_hole_2d.yaml")
    outs = []
    for hash_seed in ("1", "2"):
        out = tmp_path / f"plan{hash_seed}.json"
        env = dict(os.environ, PYTHONHASHSEED=hash_seed)
        r = subprocess.run([sys.executable, "-m", "pfplan.cli", "plan", path, "-o", str(out), "--seed", "7"],
                           cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]
    in_process = dumps(plan_document(analysis(path), solve(analysis(path)), seed=7)).encode()
    assert in_process == outs[0]


def test_the_chamfered_slot_plan_has_no_opposite_commands_above_the_slot():
    """The case of issue 7: with the earlier rule (fewest successors first) the null states
    over the chamfers commanded opposite motions (abeO 355 deg, befO 184 deg here), a
    repetitive loop the runs chattered in; goal-ward commands remove it."""
    an = analysis(str(ROOT / "tasks" / "chamfer_slot_2d.yaml"))
    old = plan(an.space, goal_ward=False, avoid_loops=False)
    free = [s.name for s in an.partition.states if s.null_force and "free" in an.partition.hypothesis_names(s)]

    def opposite_loop(sol):
        return [lp for lp in sol.loops if lp.kind == "repetitive" and
                any(a in free and b in free and sol.operators[a].central @ sol.operators[b].central < 0
                    for a in lp.component for b in lp.component if a in sol.operators and b in sol.operators)]

    assert opposite_loop(old)  # the case is reproduced
    new = solve(an)
    assert soundness(an.space, new) == []
    assert not opposite_loop(new)
    goals = {s.name for s in an.partition.states if s.goal}
    above = goal_directions(an.space, goals)  # the states outside the goal's SPs
    for s in free:  # every free-space state over the slot commands within 90 degrees of down
        if s in new.operators and s in above:
            assert new.operators[s].central[1] < 0, s


def test_where_progress_is_guaranteed_every_transition_gets_closer_to_the_goal():
    """The 3-D corner has a guaranteed (acyclic) way to the goal from every state: the plan
    must keep to it, so no loop, and each transition lowers the worst-case steps to go."""
    from pfplan.goal_distance import strong_steps

    an = analysis(str(ROOT / "tasks" / "block_corner_3d.yaml"))
    goals = {s.name for s in an.partition.states if s.goal}
    V = strong_steps(an.space, goals, set())
    assert all(np.isfinite(v) for v in V.values())
    sol = solve(an)
    assert sol.loops == [] and soundness(an.space, sol) == []
    for a, b in sol.transitions:
        assert V[b] < V[a], (a, b)
