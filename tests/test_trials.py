"""Trial draws and result summaries (pure)."""

from __future__ import annotations

import numpy as np

from conftest import ROOT
from pfplan.spec import load_task
from pfplan.trials import BIAS_FRACTION, draw_trial, summarise


def test_draws_are_reproducible_and_inside_the_stated_uncertainty():
    task = load_task(ROOT / "tasks" / "peg_hole_2d.yaml")
    U = np.asarray(task.uncertainty.position)
    a = [draw_trial(task, 5, i) for i in range(200)]
    b = [draw_trial(task, 5, i) for i in range(200)]
    assert all(np.array_equal(x.q0, y.q0) and np.array_equal(x.offset, y.offset) for x, y in zip(a, b))
    assert not np.array_equal(a[0].offset, draw_trial(task, 6, 0).offset)
    offs = np.array([d.offset for d in a])
    assert np.all(np.abs(offs) <= U) and np.all(offs.max(axis=0) > 0.8 * U)
    starts = np.array([d.q0 for d in a])
    assert np.all(np.abs(starts - task.start.configuration) <= np.asarray(task.start.spread) + 1e-12)
    bias = np.array([np.linalg.norm(d.ft_bias) for d in a])
    assert np.all(bias <= BIAS_FRACTION * task.uncertainty.force_magnitude + 1e-12)


def test_the_noise_seed_follows_the_runs_seed_and_the_trial():
    """The F/T noise, like every other draw, changes with the user's seed (it once depended on the
    trial's index alone) and is the same for the same seed and trial (the modes' pairing)."""
    task = load_task(ROOT / "tasks" / "peg_hole_2d.yaml")
    first = lambda seed, i: int(draw_trial(task, seed, i).noise_rng().integers(2 ** 32))  # noqa: E731
    assert first(5, 0) == first(5, 0)
    assert first(5, 0) != first(6, 0)
    assert first(5, 0) != first(5, 1)


def test_summary_counts_failures_by_reason():
    task = load_task(ROOT / "tasks" / "block_corner_2d.yaml")
    recs = [{"success": True, "reason": None, "time": 1.0, "peak_force": 5.0, "replans": 0, "sim_time": 1.0,
             "wall_time": 0.5},
            {"success": True, "reason": None, "time": 3.0, "peak_force": 7.0, "replans": 1, "sim_time": 3.0,
             "wall_time": 1.0},
            {"success": False, "reason": "jam", "time": 2.0, "peak_force": 9.0, "replans": 0, "sim_time": 2.0,
             "wall_time": 1.5}]
    s = summarise(task, "damping", 3, recs)
    assert s["trials"] == 3 and s["successes"] == 2 and s["failures"] == {"jam": 1}
    assert s["time_to_goal"]["mean"] == 2.0 and s["peak_force"]["max"] == 9.0
    assert s["replans"] == 1 and s["realtime_factor"] == 2.0 and s["seed"] == 3
