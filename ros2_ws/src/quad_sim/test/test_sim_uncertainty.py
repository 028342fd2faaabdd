"""Model uncertainty the controllers do not know: thrust and drag coefficient scales and the
centre-of-mass offset, checked against closed forms of the Newton-Euler terms."""
import math

import numpy as np
import pytest

from quad_sim.dynamics import PlantConfig, Simulator, state_derivative
from quad_sim.state import QuadState, WrenchCommand
from quad_sim.vehicle import (VehicleParams, allocation_matrix, hover_rotor_speed, hover_rotor_speeds,
                              load_vehicle, mix, rotor_positions, true_allocation_matrix,
                              true_rotor_positions)

AIR = PlantConfig(ground=False, max_tilt=math.pi, max_body_rate=1e6)


def at_rest(speeds, z=5.0, velocity=(0.0, 0.0, 0.0)):
    return QuadState(position=(0.0, 0.0, z), velocity=velocity, rotor_speeds=speeds)


def test_nominal_drops_every_uncertainty_and_the_defaults_have_none():
    p = load_vehicle(mass_scale=1.1, thrust_coefficient_scale=0.9, drag_coefficient_scale=1.3,
                     com_offset=(0.01, -0.02, -0.03), motor_time_constant_scale=1.5)
    assert p.uncertain and not p.nominal().uncertain and not load_vehicle().uncertain
    assert p.nominal().com_offset == (0.0, 0.0, 0.0)
    assert p.true_thrust_coefficient == pytest.approx(0.9 * p.thrust_coefficient)
    assert p.true_drag_coefficient == pytest.approx(1.3 * p.drag_coefficient)
    np.testing.assert_array_equal(allocation_matrix(p), allocation_matrix(p.nominal()))
    np.testing.assert_allclose(true_rotor_positions(p), rotor_positions(p) - [0.01, -0.02, -0.03])
    assert p.to_dict()["com_offset"] == [0.01, -0.02, -0.03]


@pytest.mark.parametrize("bad, field", [({"thrust_coefficient_scale": 0.0}, "thrust_coefficient_scale"),
                                        ({"drag_coefficient_scale": -1.0}, "drag_coefficient_scale"),
                                        ({"com_offset": (0.2, 0.0, 0.0)}, "com_offset"),
                                        ({"com_offset": (0.0, 0.0)}, "com_offset"),
                                        ({"com_offset": (math.nan, 0.0, 0.0)}, "com_offset"),
                                        ({"thrust_coefficient_scale": 0.4}, "thrust_coefficient")])
def test_bad_uncertainty_is_refused_naming_the_field(bad, field):
    with pytest.raises(ValueError, match=field):
        VehicleParams(**bad)


def test_thrust_scale_changes_the_realised_thrust_not_the_commanded_one():
    """The mixer inverts the nominal k_f: a commanded thrust T comes out as scale * T."""
    p = load_vehicle(thrust_coefficient_scale=0.9, linear_drag=(0.0, 0.0, 0.0))
    speeds, saturated = mix(p, p.hover_thrust, (0.0, 0.0, 0.0))
    assert not saturated
    d = state_derivative(p, at_rest(speeds), speeds, config=AIR)
    assert d[5] == pytest.approx(0.9 * p.hover_thrust / p.true_mass - p.gravity, rel=1e-12)
    np.testing.assert_allclose(d[10:13], 0.0, atol=1e-12)
    # The true plant hovers at the speed that the true k_f needs.
    hover = hover_rotor_speed(p)
    assert 4 * p.true_thrust_coefficient * hover ** 2 == pytest.approx(p.true_hover_thrust)
    d = state_derivative(p, at_rest([hover] * 4), [hover] * 4, config=AIR)
    assert d[5] == pytest.approx(0.0, abs=1e-12)


def test_drag_coefficient_scale_changes_the_realised_yaw_torque():
    p = load_vehicle(drag_coefficient_scale=1.3)
    speeds, _ = mix(p, p.hover_thrust, (0.0, 0.0, 0.05))
    d = state_derivative(p, at_rest(speeds), speeds, config=AIR)
    # No roll/pitch torque, 1.3 x the commanded yaw torque (the gyroscopic terms vanish at rest).
    assert d[12] == pytest.approx(1.3 * 0.05 / p.true_inertia[2], rel=1e-9)
    np.testing.assert_allclose(d[10:12], 0.0, atol=1e-9)


@pytest.mark.parametrize("offset", [(0.012, 0.0, 0.0), (0.0, -0.01, 0.0), (0.008, 0.006, -0.03)])
def test_equal_rotor_speeds_tip_the_vehicle_towards_its_centre_of_mass(offset):
    """Thrust T along body +z at the geometric centre, -c from the CoM: its moment about the CoM
    is (-c) x (T e_z) = T (-c_y, c_x, 0), so a forward CoM pitches the nose down (+pitch, FLU)."""
    p = load_vehicle(com_offset=offset)
    w = hover_rotor_speed(p)
    d = state_derivative(p, at_rest([w] * 4), [w] * 4, config=AIR)
    thrust = p.true_hover_thrust
    cx, cy, _ = offset
    np.testing.assert_allclose(d[10:13], [-thrust * cy / p.true_inertia[0], thrust * cx / p.true_inertia[1], 0.0],
                               rtol=1e-9, atol=1e-12)
    assert d[5] == pytest.approx(0.0, abs=1e-9)     # the thrust itself is unchanged


def test_hover_trim_with_a_forward_centre_of_mass_matches_the_closed_form():
    """x layout, CoM c_x ahead of the centre: the front rotors (1 and 4) carry
    m g / 4 (1 + c_x / l) and the rear ones m g / 4 (1 - c_x / l), l = arm / sqrt(2), so that
    the thrust's moment about the CoM vanishes; the yaw reactions of each pair cancel."""
    cx = 0.015
    p = load_vehicle(com_offset=(cx, 0.0, 0.0), mass_scale=1.1)
    speeds = np.array(hover_rotor_speeds(p))
    thrusts = p.true_thrust_coefficient * speeds ** 2
    weight, arm = p.true_hover_thrust, p.arm_length / math.sqrt(2.0)
    np.testing.assert_allclose(thrusts[[0, 3]], weight / 4 * (1 + cx / arm), rtol=1e-12)
    np.testing.assert_allclose(thrusts[[1, 2]], weight / 4 * (1 - cx / arm), rtol=1e-12)
    d = state_derivative(p, at_rest(speeds), speeds, config=AIR)
    np.testing.assert_allclose(d[3:6], 0.0, atol=1e-12)
    np.testing.assert_allclose(d[10:13], 0.0, atol=1e-9)
    # The trim is what the true allocation maps to the weight and no torque.
    np.testing.assert_allclose(true_allocation_matrix(p) @ speeds ** 2, [weight, 0.0, 0.0, 0.0], atol=1e-12)


def test_trimmed_hover_stays_put_over_seconds():
    p = load_vehicle(com_offset=(0.01, -0.008, -0.02), thrust_coefficient_scale=1.1)
    sim = Simulator(p, AIR, initial_state=at_rest(hover_rotor_speeds(p)))
    for _ in range(500):
        sim.step_rotors(hover_rotor_speeds(p), 0.004)
    np.testing.assert_allclose(sim.state.position, [0.0, 0.0, 5.0], atol=1e-9)
    np.testing.assert_allclose(sim.state.angular_velocity, 0.0, atol=1e-9)


def test_drag_at_the_geometric_centre_pitches_a_vehicle_with_a_low_centre_of_mass():
    """Symmetric case, c = (0, 0, c_z): flying level along +x at v, the body drag -d_x v acts
    at the geometric centre, -c from the CoM; its moment about the CoM is (-c) x F =
    (0, -c_z F_x, 0) = (0, c_z d_x v, 0): with the CoM below (c_z < 0) the nose comes up."""
    cz, v = -0.04, 3.0
    p = load_vehicle(com_offset=(0.0, 0.0, cz))
    w = hover_rotor_speeds(p)
    d = state_derivative(p, at_rest(w, velocity=(v, 0.0, 0.0)), w, config=AIR)
    expected = cz * p.linear_drag[0] * v / p.true_inertia[1]
    assert expected < 0.0
    np.testing.assert_allclose(d[10:13], [0.0, expected, 0.0], rtol=1e-9, atol=1e-12)
    # Without the offset the same flight has no drag moment at all.
    q = load_vehicle()
    d0 = state_derivative(q, at_rest(hover_rotor_speeds(q), velocity=(v, 0.0, 0.0)), hover_rotor_speeds(q), config=AIR)
    np.testing.assert_allclose(d0[10:13], 0.0, atol=1e-12)


def test_without_uncertainty_the_plant_is_bit_identical_to_the_nominal_one():
    """Scales of 1 and no offset take the nominal allocation object itself: the benchmark's
    flights do not move by a bit."""
    p = load_vehicle(mass_scale=1.1, inertia_scale=1.15)
    np.testing.assert_array_equal(true_allocation_matrix(p), allocation_matrix(p))
    a = Simulator(p, initial_state=at_rest(hover_rotor_speeds(p)))
    b = Simulator(p.replace(com_offset=(0.0, 0.0, 0.0), thrust_coefficient_scale=1.0),
                  initial_state=at_rest(hover_rotor_speeds(p)))
    for k in range(200):
        cmd = WrenchCommand(p.hover_thrust + 0.5 * math.sin(0.1 * k), (0.01 * math.cos(0.2 * k), 0.0, 0.001))
        a.step(cmd, 0.004)
        b.step(cmd, 0.004)
    np.testing.assert_array_equal(a.state_vector(), b.state_vector())
