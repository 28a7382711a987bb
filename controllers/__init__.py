"""The Drake side's control systems: damping, stiffness and hybrid (DESIGN.md §6).

Import from the submodules (``controllers.command``, ``controllers.registry``, …): the
current editable install registers this directory as a namespace package, in which case
this ``__init__`` is not run.
"""

from controllers.base import CommandController
from controllers.command import Command, Policy, constant_policy
from controllers.damping import DampingController
from controllers.hybrid import HybridController
from controllers.registry import CONTROLLERS
from controllers.stiffness import StiffnessController

__all__ = ["Command", "Policy", "constant_policy", "CommandController",
           "DampingController", "StiffnessController", "HybridController", "CONTROLLERS"]
