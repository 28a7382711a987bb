"""pfplan: fine-motion planning under uncertainty with position/force states.

The planner core (this package) is pure: numpy, networkx, scipy and python-fcl.
It never imports pydrake; the Drake side lives in ``models/`` and ``controllers/``.

Pipeline (see ``pfplan.pipeline``)::

    spec -> geometry -> contact_space -> pfstates + cgraph -> operators -> planner -> plan_io
"""

__version__ = "0.1.0"
