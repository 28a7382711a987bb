"""The controller class of each control mode."""

from controllers.damping import DampingController
from controllers.hybrid import HybridController
from controllers.stiffness import StiffnessController

CONTROLLERS = {"damping": DampingController, "stiffness": StiffnessController, "hybrid": HybridController}
