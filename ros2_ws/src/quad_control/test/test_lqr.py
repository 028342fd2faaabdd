"""LQR: hover linearisation against the plant core, CARE gains, cascade realisation."""
import math

import numpy as np
import pytest

from quad_control.base import Reference
from quad_control.lqr import LQRConfig, LQRController, hover_linearisation
from quad_sim.dynamics import PlantConfig, state_derivative
from quad_sim.state import QuadState, quaternion_from_euler
from quad_sim.vehicle import allocation_matrix, load_vehicle

# The linear model neglects drag and rotor gyroscopics, so the plant is checked without them.
VEHICLE = load_vehicle(linear_drag=[0.0, 0.0, 0.0], rotor_inertia=0.0)


def plant_12(x, u):
    """12-state derivative [p', v', euler', omega'] of the plant core (no motor lag)."""
    roll, pitch, yaw = x[6:9]
    state = QuadState(position=x[0:3], velocity=x[3:6],
                      quaternion=quaternion_from_euler(roll, pitch, yaw), angular_velocity=x[9:12])
    speeds = np.sqrt(np.linalg.solve(allocation_matrix(VEHICLE), u))
    d = state_derivative(VEHICLE, state, speeds, config=PlantConfig(motor_lag=False))
    p, q, r = x[9:12]
    # Z-Y-X Euler angle rates from body rates.
    euler_rate = [p + math.tan(pitch) * (q * math.sin(roll) + r * math.cos(roll)),
                  q * math.cos(roll) - r * math.sin(roll),
                  (q * math.sin(roll) + r * math.cos(roll)) / math.cos(pitch)]
    return np.concatenate([d[0:3], d[3:6], euler_rate, d[10:13]])


def test_linearisation_matches_plant_jacobian():
    x0 = np.zeros(12)
    x0[2] = 3.0
    u0 = np.array([VEHICLE.hover_thrust, 0.0, 0.0, 0.0])
    eps = 1e-6
    a_num = np.column_stack([(plant_12(x0 + eps * e, u0) - plant_12(x0 - eps * e, u0)) / (2 * eps)
                             for e in np.eye(12)])
    b_num = np.column_stack([(plant_12(x0, u0 + eps * e) - plant_12(x0, u0 - eps * e)) / (2 * eps)
                             for e in np.eye(4)])
    a, b = hover_linearisation(VEHICLE)
    np.testing.assert_allclose(a, a_num, atol=1e-6)
    np.testing.assert_allclose(b, b_num, atol=1e-6 * np.abs(b).max())


def test_integral_augmentation_shape():
    a, b = hover_linearisation(VEHICLE, integral=True)
    assert a.shape == (16, 16) and b.shape == (16, 4)
    assert a[12, 0] == a[13, 1] == a[14, 2] == a[15, 8] == 1.0


def test_altitude_block_matches_closed_form_double_integrator_lqr():
    c = LQRConfig(integral=False)
    ctrl = LQRController(VEHICLE, c)
    b = 1.0 / VEHICLE.mass
    q1, q2, r = c.q_pos_z, c.q_vel_z, c.r_thrust
    k1 = math.sqrt(q1 / r)
    k2 = math.sqrt(2.0 * math.sqrt(q1 * b * b / r) + q2 * b * b / r) / b
    np.testing.assert_allclose(ctrl.K[0, [2, 5]], [k1, k2], rtol=1e-8)


@pytest.mark.parametrize("integral", [False, True])
def test_closed_loop_linear_model_is_stable(integral):
    ctrl = LQRController(VEHICLE, LQRConfig(integral=integral))
    eig = np.linalg.eigvals(ctrl.A - ctrl.B @ ctrl.K)
    assert eig.real.max() < -1e-3


def test_gain_is_optimal_for_its_weights():
    """K minimises the quadratic cost: any perturbed stabilising gain costs more."""
    import scipy.linalg
    ctrl = LQRController(VEHICLE)
    a, b, k = ctrl.A, ctrl.B, ctrl.K
    c = ctrl.config
    q = np.diag([c.q_pos_xy, c.q_pos_xy, c.q_pos_z, c.q_vel_xy, c.q_vel_xy, c.q_vel_z,
                 c.q_att_rp, c.q_att_rp, c.q_att_yaw, c.q_rate_rp, c.q_rate_rp, c.q_rate_yaw,
                 c.q_int_xy, c.q_int_xy, c.q_int_z, c.q_int_yaw])
    r = np.diag([c.r_thrust, c.r_torque_rp, c.r_torque_rp, c.r_torque_yaw])

    def cost(gain):
        acl = a - b @ gain
        if np.linalg.eigvals(acl).real.max() >= 0:
            return math.inf
        s = scipy.linalg.solve_continuous_lyapunov(acl.T, -(q + gain.T @ r @ gain))
        return np.trace(s)          # expected cost over unit-covariance initial states

    best = cost(k)
    rng = np.random.default_rng(1)
    for _ in range(20):
        assert cost(k + 1e-3 * np.abs(k).max() * rng.normal(size=k.shape)) > best


@pytest.mark.parametrize("integral", [False, True])
def test_cascade_reproduces_full_state_feedback_near_hover(integral):
    ctrl = LQRController(VEHICLE, LQRConfig(integral=integral))
    rng = np.random.default_rng(0)
    for _ in range(5):
        dx = rng.normal(size=12) * 1e-5
        ctrl.reset()
        state = QuadState(position=dx[0:3] + [0, 0, 3], velocity=dx[3:6],
                          quaternion=quaternion_from_euler(*dx[6:9]), angular_velocity=dx[9:12])
        cmd = ctrl.update(0.0, state, Reference(position=[0, 0, 3]))
        du = cmd.as_array() - [VEHICLE.hover_thrust, 0, 0, 0]
        expected = -ctrl.K[:, :12] @ dx
        np.testing.assert_allclose(du, expected, rtol=2e-3, atol=1e-9 * np.abs(expected).max())


def test_set_vehicle_recomputes_gains():
    ctrl = LQRController(VEHICLE)
    k_before = ctrl.K.copy()
    heavier = VEHICLE.replace(mass=2.0, inertia=(0.03, 0.03, 0.05))
    ctrl.set_vehicle(heavier)
    assert not np.allclose(ctrl.K, k_before)
    np.testing.assert_allclose(ctrl.K, LQRController(heavier).K)
    a, b = hover_linearisation(heavier, integral=True)
    np.testing.assert_allclose(ctrl.B, b)
