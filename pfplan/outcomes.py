"""How a trial ends: the executor's verdicts and the trial runner's failure reasons.

The values are the strings written in results documents (``"reason"`` and ``"failures"``);
:class:`Outcome` is a ``StrEnum``, so a member is equal to, prints as and serialises as
its string.
"""

from __future__ import annotations

from enum import StrEnum


class Outcome(StrEnum):
    """The end of a run."""

    SUCCESS = "success"  #: the executor recognised a goal state on a firm reading
    JAM = "jam"  #: a non-goal force state held while the pose stayed still
    LOOP_LIMIT = "loop limit"  #: a loop met at run time that re-planning could not escape
    TIMEOUT = "timeout"  #: the run ended without a verdict
    REPLAN_FAILED = "replan failed"  #: no plan from a state outside SOLGraph
    GOAL_NOT_CONFIRMED = "goal not confirmed"  #: success claimed, but the true contacts miss a goal part
    GOAL_NOT_TOUCHED = "goal not touched"  #: position-only baseline: the goal parts are not all touched
    ARRIVED = "arrived"  #: position-only baseline: at the nominal goal configuration
    STALLED = "stalled"  #: position-only baseline: blocked short of it
    SEARCH_FAILED = "search failed"  #: spiral baseline: the search reached its radius without finding the hole
    STOPPED = "stopped"  #: a trial ended by its ``stop_fn`` (tests and benchmarks)
