"""Property tests over generated tasks: any block-in-a-corner has the paper's partition,
a sound plan and the common operator into the corner, whatever its sizes and uncertainty."""

from __future__ import annotations

import networkx as nx
import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pfplan.pipeline import analyse, solve
from pfplan.solution import soundness
from pfplan.spec import task_from_dict
from test_pfstates import PAPER_EDGES, PAPER_STATES


def corner_task(side, x0, y0, u, phi):
    """A square block of ``side`` into the corner at (x0, y0), uncertainty ``u`` and ``phi``."""
    return task_from_dict({
        "name": "corner", "dofs": ["x", "y"],
        "moving": {"name": "block", "shape": "box", "size": [side, side, side], "position": [side / 2, side / 2, 0]},
        "environment": [
            {"name": "floor", "shape": "box", "size": [0.3, 0.05, 0.1], "position": [x0 + 0.15, y0 - 0.025, 0]},
            {"name": "wall", "shape": "box", "size": [0.05, 0.3, 0.1], "position": [x0 - 0.025, y0 + 0.15, 0]},
        ],
        "workspace": {"x": [x0 - 0.01, x0 + 0.12], "y": [y0 - 0.01, y0 + 0.12]},
        "start": {"configuration": [x0 + 0.08, y0 + 0.04], "spread": [0.004, 0.004]},
        "goal": {"contacts": ["floor", "wall"]},
        "uncertainty": {"position": [u, u], "force_magnitude": 0.5, "force_angle": phi},
    })


@settings(max_examples=8, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(side=st.floats(0.02, 0.06), x0=st.floats(-0.02, 0.02), y0=st.floats(-0.02, 0.02),
       u=st.floats(0.0015, 0.005), phi=st.floats(0.08, 0.35))
def test_any_corner_has_the_papers_partition_a_sound_plan_and_the_corner_operator(side, x0, y0, u, phi):
    an = analyse(corner_task(side, x0, y0, u, phi))
    part = an.partition
    assert set(part.names) == PAPER_STATES
    assert {tuple(sorted(e)) for e in an.cgraph.edges()} == {tuple(sorted(e)) for e in PAPER_EDGES}
    sol = solve(an)
    assert soundness(an.space, sol) == []
    g = sol.graph()
    assert all(nx.has_path(g, s, "abAB") for s in sol.states)
    # from aO the common operator is the cone into the corner, U_phi away from both walls
    common = solve(an, "aO").common
    assert common is not None
    ang = part.dirs.angles_deg()[common.mask]
    sp, u_phi = np.degrees(part.dirs.spacing), np.degrees(phi)
    assert ang.min() >= 180 + u_phi - sp and ang.max() <= 270 - u_phi + sp
