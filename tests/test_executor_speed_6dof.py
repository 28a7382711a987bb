"""The six-dof executor's fast paths give the slow paths' values bit for bit (issue 9, issue 11 item 7).

The executor's re-plans, the operators' control specs and the force states' cones ask the generalized
normals of many contacts at one configuration; :func:`pfplan.features.normals_at` computes the pose and
the chain's axes once for all of them (:func:`pfplan.kinematics.chain_at`) instead of once per contact.
Each shortcut is compared with the expression it replaced on random contacts and configurations: the
decisions of a trial must not change by one bit.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pfplan.features import BasicContact, Feature, normals_at
from pfplan.kinematics import chain_at, point_jacobian, pose_from_q

DOF_SETS = [("x", "y", "z", "rx", "ry", "rz"), ("x", "z", "ry"), ("x", "y", "rz"), ("y", "rx")]
VEC = arrays(np.float64, 3, elements=st.floats(-0.05, 0.05, allow_nan=False, width=64))
UNIT = arrays(np.float64, 3, elements=st.floats(-1.0, 1.0, allow_nan=False, width=64)).filter(
    lambda v: np.linalg.norm(v) > 0.1).map(lambda v: v / np.linalg.norm(v))


@st.composite
def contacts_and_q(draw):
    dofs = draw(st.sampled_from(DOF_SETS))
    n = len(dofs)
    scales = np.array([1.0 if d in ("x", "y", "z") else 0.02 for d in dofs])
    out = []
    for _ in range(draw(st.integers(1, 6))):
        kind = draw(st.sampled_from(["face-env", "face-moving", "edge-edge"]))
        out.append(BasicContact(Feature(-1, "vertex", 0), Feature(0, "face", 0), dofs, scales, kind, draw(VEC),
                                draw(VEC), draw(UNIT), draw(UNIT), draw(st.sampled_from([1.0, -1.0]))))
    q = draw(arrays(np.float64, n, elements=st.floats(-0.2, 0.2, allow_nan=False, width=64)))
    return out, q


@settings(max_examples=150, deadline=None)
@given(contacts_and_q(), VEC)
def test_point_jacobian_with_the_chain_is_the_one_without_bit_for_bit(cq, p_W):
    contacts, q = cq
    dofs = contacts[0].dofs
    chain = chain_at(dofs, q)
    assert np.array_equal(chain.X, pose_from_q(dofs, q))
    assert np.array_equal(point_jacobian(dofs, q, p_W, chain), point_jacobian(dofs, q, p_W))


# an edge-edge contact drawn with its edges parallel has no normal (0/0: NaN rows, compared bit for bit all the
# same); the plans never hold one (README, six dofs: such a pair is written as vertex-face and face-vertex contacts)
@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning",
                            "ignore:divide by zero encountered:RuntimeWarning")
@settings(max_examples=150, deadline=None)
@given(contacts_and_q())
def test_normals_of_many_contacts_at_one_configuration_are_each_contacts_normal_bit_for_bit(cq):
    contacts, q = cq
    slow = np.stack([c.normal_at(q) for c in contacts])
    fast = normals_at(contacts, q)
    assert fast.shape == slow.shape
    assert fast.tobytes() == slow.tobytes()


def test_a_chain_of_another_configuration_gives_other_normals():
    """The test above can fail: a chain taken at another turn gives other normals."""
    dofs = DOF_SETS[0]
    c = BasicContact(Feature(-1, "vertex", 0), Feature(0, "face", 0), dofs, np.array([1, 1, 1, .02, .02, .02]),
                     "face-moving", np.array([0.01, 0.0, 0.0]), np.zeros(3), np.array([1.0, 0.0, 0.0]), np.zeros(3))
    q = np.array([0.0, 0.0, 0.0, 0.1, -0.2, 0.3])
    other = chain_at(dofs, q + np.r_[0, 0, 0, 0, 0.05, 0])
    assert not np.array_equal(c.normal_at(q, other), c.normal_at(q))


def test_the_kinematics_and_features_examples_hold():
    import doctest

    import pfplan.features
    import pfplan.kinematics

    assert doctest.testmod(pfplan.kinematics).failed == 0
    assert doctest.testmod(pfplan.features).failed == 0
