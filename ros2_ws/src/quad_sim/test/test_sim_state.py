import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from quad_sim.state import (QuadState, WrenchCommand, euler_from_quaternion,
                            quaternion_from_euler, quaternion_to_rotation_matrix)


def test_rotation_matrix_matches_scipy_xyzw_order():
    rng = np.random.default_rng(3)
    for q in Rotation.random(20, random_state=rng).as_quat():
        np.testing.assert_allclose(quaternion_to_rotation_matrix(q),
                                   Rotation.from_quat(q).as_matrix(), atol=1e-12)


def test_euler_round_trip_and_zyx_convention():
    rng = np.random.default_rng(4)
    for _ in range(20):
        rpy = rng.uniform([-3, -1.5, -3], [3, 1.5, 3])
        q = quaternion_from_euler(*rpy)
        np.testing.assert_allclose(euler_from_quaternion(q), rpy, atol=1e-9)
        expected = Rotation.from_euler("ZYX", rpy[::-1]).as_matrix()
        np.testing.assert_allclose(quaternion_to_rotation_matrix(q), expected, atol=1e-12)


def test_at_rest_and_copy_are_independent():
    s = QuadState.at_rest(position=(1.0, 2.0, 3.0), yaw=0.7)
    np.testing.assert_allclose(s.euler(), [0.0, 0.0, 0.7], atol=1e-12)
    np.testing.assert_allclose(s.rotation_matrix() @ [1, 0, 0], [math.cos(0.7), math.sin(0.7), 0],
                               atol=1e-12)
    c = s.copy()
    c.position[0] = 99.0
    assert s.position[0] == 1.0
    np.testing.assert_array_equal(QuadState.from_vector(s.as_vector()).as_vector(), s.as_vector())


def test_state_and_command_validate_shapes():
    with pytest.raises(ValueError, match="position"):
        QuadState(position=(0.0, 1.0))
    with pytest.raises(ValueError, match="torque"):
        WrenchCommand(1.0, (0.0, 1.0))
    assert not WrenchCommand(float("nan")).is_finite()
    np.testing.assert_array_equal(WrenchCommand(2.0, (0.1, 0.2, 0.3)).as_array(), [2.0, 0.1, 0.2, 0.3])
