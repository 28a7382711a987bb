"""Statistics of a comparison of control modes (``pfplan compare``): intervals and paired tests.

Pure, and scipy's rather than our own:

* the success rate's 95 % **Wilson score interval**
  (``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")``);
* **McNemar's exact test** on paired outcomes: trial k of mode A and trial k of mode B share
  the draw (environment offset, sensor error, start), so only the discordant pairs tell the
  modes apart. With ``b`` trials where only A succeeded and ``c`` where only B did, the
  two-sided p-value is the exact binomial test of ``b`` successes in ``b + c`` at 1/2
  (``scipy.stats.binomtest``); 1 when no pair is discordant.

>>> [round(x, 4) for x in wilson_interval(8, 10)]
[0.4902, 0.9433]
>>> round(mcnemar_exact([True] * 6 + [False] * 4, [False] * 6 + [False] * 4), 5)
0.03125
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

#: confidence level of the success-rate intervals
CONFIDENCE = 0.95


def wilson_interval(successes: int, trials: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The Wilson score interval ``(lo, hi)`` of a success rate of ``successes`` in ``trials``.

    Raises
    ------
    ValueError
        ``trials`` < 1 or ``successes`` outside ``[0, trials]``.
    """
    from scipy.stats import binomtest

    if trials < 1 or not 0 <= successes <= trials:
        raise ValueError(f"wilson_interval: expected 0 <= successes <= trials >= 1, got {successes} of {trials}")
    ci = binomtest(int(successes), int(trials)).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


def discordant(a: Sequence[bool], b: Sequence[bool]) -> tuple[int, int]:
    """``(only_a, only_b)``: pairs where only A succeeded, and where only B did.

    Raises
    ------
    ValueError
        The two runs do not have the same number of trials.
    """
    if len(a) != len(b):
        raise ValueError(f"paired outcomes: expected runs of the same length, got {len(a)} and {len(b)}")
    x, y = np.asarray(a, bool), np.asarray(b, bool)
    return int(np.sum(x & ~y)), int(np.sum(~x & y))


def mcnemar_exact(a: Sequence[bool], b: Sequence[bool]) -> float:
    """Two-sided p-value of McNemar's exact test on paired outcomes ``a[k]``, ``b[k]``."""
    from scipy.stats import binomtest

    only_a, only_b = discordant(a, b)
    if only_a + only_b == 0:
        return 1.0
    return float(binomtest(only_a, only_a + only_b, 0.5).pvalue)


def outcomes(summary: dict) -> list[bool]:
    """The success of each trial of a results document, in trial order."""
    return [bool(r["success"]) for r in sorted(summary["runs"], key=lambda r: r["trial"])]


def row(summary: dict, sweep: dict | None = None) -> dict:
    """One row of ``compare --json``: a mode's results with the Wilson interval of its rate."""
    n, k = summary["trials"], summary["successes"]
    lo, hi = wilson_interval(k, n)
    return {"mode": summary["mode"], "sweep": sweep, "trials": n, "successes": k,
            "success_rate": k / n, "ci": [lo, hi], "time_to_goal": summary["time_to_goal"],
            "peak_force": summary["peak_force"], "replans": summary["replans"], "failures": summary["failures"]}


def pairs(summaries: list[dict], sweep: dict | None = None) -> list[dict]:
    """McNemar's exact p-value for every pair of modes run on the same draws (same sweep point)."""
    out = []
    for x, y in itertools.combinations(summaries, 2):
        ox, oy = outcomes(x), outcomes(y)
        only_a, only_b = discordant(ox, oy)
        out.append({"a": x["mode"], "b": y["mode"], "sweep": sweep, "only_a": only_a, "only_b": only_b,
                    "p_value": mcnemar_exact(ox, oy)})
    return out
