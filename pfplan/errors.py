"""Exceptions of pfplan: every failure is one of these, never a silent ``None``.

The CLI turns each into one line on stderr and a non-zero exit code.
"""


class PfplanError(Exception):
    """Base class of every error pfplan raises on purpose."""

    exit_code = 1


class TaskError(PfplanError):
    """The task file is malformed or describes an impossible set-up."""

    exit_code = 2


class GeometryError(PfplanError):
    """The geometry cannot be built or sampled (e.g. the start is inside an obstacle)."""

    exit_code = 2


class NoPlanError(PfplanError):
    """No plan exists: the planner says which state has no way to the goal and why."""

    exit_code = 3


class PlanFileError(PfplanError):
    """A plan file is unreadable or does not belong to the task."""

    exit_code = 2


class UnknownStateError(PfplanError):
    """A PF-state name that the partition does not have (e.g. ``--from XYZ``)."""

    exit_code = 2


class UnsupportedTaskError(PfplanError):
    """A valid task the planner cannot handle yet (rotations, more than 3 dof, a grid too big)."""

    exit_code = 4


class UsageError(PfplanError):
    """A command-line value that is out of range or inconsistent (the flag is named)."""

    exit_code = 2


class DependencyError(PfplanError):
    """A part of pfplan that needs a package that is not installed (e.g. Drake for ``simulate``)."""

    exit_code = 4
