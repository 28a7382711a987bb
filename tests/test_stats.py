"""Statistics of pfplan compare against values worked out by hand (pfplan/stats.py)."""

from __future__ import annotations

import math

import pytest

from pfplan.stats import discordant, mcnemar_exact, pairs, row, wilson_interval


def _wilson_by_hand(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


@pytest.mark.parametrize("k,n,lo,hi", [(8, 10, 0.4902, 0.9433), (0, 10, 0.0, 0.2775), (10, 10, 0.7225, 1.0),
                                       (1, 1, 0.2065, 1.0), (0, 1, 0.0, 0.7935), (95, 100, 0.8882, 0.9785)])
def test_wilson_intervals_match_hand_computed_values(k, n, lo, hi):
    got = wilson_interval(k, n)
    assert got == pytest.approx((lo, hi), abs=5e-5)
    assert got == pytest.approx(_wilson_by_hand(k, n), abs=1e-9)


def test_a_wilson_interval_of_no_trials_is_refused():
    with pytest.raises(ValueError, match="0 <= successes <= trials"):
        wilson_interval(3, 2)


def test_mcnemar_counts_only_the_discordant_pairs():
    # 6 pairs only A succeeded, 0 only B, plus concordant pairs that must not matter: p = 2 * 0.5**6
    a = [True] * 6 + [True] * 5 + [False] * 3
    b = [False] * 6 + [True] * 5 + [False] * 3
    assert discordant(a, b) == (6, 0)
    assert mcnemar_exact(a, b) == pytest.approx(0.03125, abs=1e-12)
    assert mcnemar_exact(b, a) == pytest.approx(0.03125, abs=1e-12)


@pytest.mark.parametrize("only_a,only_b,p", [(9, 1, 22 / 1024), (3, 3, 1.0), (1, 0, 1.0), (0, 0, 1.0),
                                             (7, 2, 2 * (1 + 9 + 36) / 512)])
def test_mcnemar_exact_p_values(only_a, only_b, p):
    a = [True] * only_a + [False] * only_b + [True, False]
    b = [False] * only_a + [True] * only_b + [True, False]
    assert mcnemar_exact(a, b) == pytest.approx(p, abs=1e-12)


def test_paired_runs_must_have_the_same_length():
    with pytest.raises(ValueError, match="same length"):
        mcnemar_exact([True], [True, False])


def _summary(mode, successes):
    runs = [{"trial": i, "success": s} for i, s in enumerate(successes)]
    k = sum(successes)
    return {"mode": mode, "trials": len(runs), "successes": k, "runs": runs[::-1],  # order must not matter
            "time_to_goal": {"mean": 1.0, "p95": 2.0}, "peak_force": {"mean": 3.0, "max": 4.0}, "replans": 0,
            "failures": {"jam": len(runs) - k} if k < len(runs) else {}}


def test_rows_and_pairs_of_a_comparison():
    a = _summary("damping", [True] * 9 + [True])
    b = _summary("position", [False] * 9 + [True])
    r = row(b, {"position": 2.0})
    assert r["mode"] == "position" and r["sweep"] == {"position": 2.0} and r["successes"] == 1
    assert r["ci"] == pytest.approx(_wilson_by_hand(1, 10)) and r["failures"] == {"jam": 9}
    (p,) = pairs([a, b])
    assert (p["a"], p["b"], p["only_a"], p["only_b"]) == ("damping", "position", 9, 0)
    assert p["p_value"] == pytest.approx(2 / 512)
