"""Contact sampling: the batched generalized normals are the per-sample ones, bit for bit."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import ROOT
from pfplan.contact_sampling import generalized_normals
from pfplan.geometry import dof_scales
from pfplan.kinematics import full_configurations, rotations_rpy
from pfplan.spec import load_task

def _jacobian(task, q: np.ndarray, p_W: np.ndarray, eps: float = 1e-7) -> np.ndarray:
    """The per-sample central-difference Jacobian the sampling used before the batch (the reference)."""
    n = len(q)
    step = np.eye(n) * eps
    full = full_configurations(task.dofs, np.vstack([q[None], q + step, q - step]))
    X = np.zeros((2 * n + 1, 4, 4))
    X[:, :3, :3] = rotations_rpy(full[:, 3:])
    X[:, :3, 3] = full[:, :3]
    X[:, 3, 3] = 1.0
    p_M = X[0, :3, :3].T @ (p_W - X[0, :3, 3])
    J = np.zeros((3, n))
    for i in range(n):
        Xp, Xm = X[1 + i], X[1 + n + i]
        J[:, i] = ((Xp[:3, :3] @ p_M + Xp[:3, 3]) - (Xm[:3, :3] @ p_M + Xm[:3, 3])) / (2 * eps)
    return J


def generalized_normal(task, q, p_W, n_W, scales):
    """One sample's unit generalized normal, as the sampling computed it before the batch."""
    g = _jacobian(task, q, p_W).T @ n_W / scales
    norm = np.linalg.norm(g)
    return g / norm if norm > 1e-12 else g


TASKS = {name: load_task(ROOT / "tasks" / f"{name}.yaml") for name in ("peg_hole_3dof", "peg_hole_ry", "peg_hole_6dof")}


@settings(max_examples=30, deadline=None, derandomize=True)
@given(name=st.sampled_from(sorted(TASKS)), k=st.integers(1, 40), seed=st.integers(0, 2**32 - 1))
def test_batched_generalized_normals_are_the_per_sample_ones_bit_for_bit(name, k, seed):
    """The plan files carry these normals unrounded (the hybrid specs' force bases), so the batch
    must give the same bits as one sample at a time, not merely close values."""
    task = TASKS[name]
    rng = np.random.default_rng(seed)
    ws = np.asarray(task.workspace, dtype=float)
    Q = rng.uniform(ws[:, 0], ws[:, 1], (k, task.n))
    P_W = rng.uniform(-0.02, 0.02, (k, 3))
    N_W = rng.normal(size=(k, 3))
    N_W /= np.linalg.norm(N_W, axis=1, keepdims=True)
    scales = dof_scales(task)
    one_by_one = np.array([generalized_normal(task, Q[i], P_W[i], N_W[i], scales) for i in range(k)])
    batch = generalized_normals(task, Q, P_W, N_W, scales)
    assert batch.shape == (k, task.n)
    assert np.array_equal(batch.view(np.int64), one_by_one.view(np.int64))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=3, max_size=3), min_size=1, max_size=8))
def test_mean_rows_is_numpys_mean_bit_for_bit(rows):
    """The contact space's mean of a sample's contact normals and points equals np.mean(axis=0) exactly
    (1 to 8 contacts, the most FCL reports there)."""
    from pfplan.contact_sampling import mean_rows

    rows = [np.array(r) for r in rows]
    assert mean_rows(rows).tobytes() == np.mean(rows, axis=0).tobytes()
