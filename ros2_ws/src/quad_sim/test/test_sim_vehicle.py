import dataclasses
import math

import numpy as np
import pytest
import yaml

from quad_sim.paths import config_path
from quad_sim.vehicle import (ROTOR_LAYOUTS, VehicleParams, allocation_matrix, hover_rotor_speed,
                              load_vehicle, mix, net_rotor_speed, rotor_positions, rotor_wrench)


def test_packaged_yaml_matches_dataclass_defaults():
    assert load_vehicle() == VehicleParams()
    with open(config_path("vehicle_default.yaml")) as fh:
        keys = set(yaml.safe_load(fh))
    assert keys == {f.name for f in dataclasses.fields(VehicleParams)}


def test_default_is_a_medium_quadrotor():
    p = load_vehicle()
    assert 1.0 <= p.mass <= 2.0
    assert 1.8 < p.max_thrust / p.hover_thrust < 3.0
    assert p.rotor_speed_min < hover_rotor_speed(p) < p.rotor_speed_max


def test_overrides_and_uncertainty_scales():
    p = load_vehicle(mass_scale=1.2, inertia_scale=0.8)
    assert p.true_mass == pytest.approx(1.2 * p.mass)
    assert p.true_inertia == pytest.approx(tuple(0.8 * i for i in p.inertia))
    assert p.hover_thrust == pytest.approx(p.mass * p.gravity)
    assert p.true_hover_thrust == pytest.approx(1.2 * p.hover_thrust)
    n = p.nominal()
    assert n.mass_scale == 1.0 and n.inertia_scale == 1.0 and n.mass == p.mass
    assert load_vehicle(motor_time_constant_scale=2.0).nominal() == n


@pytest.mark.parametrize("override, field", [
    ({"mass": -1.0}, "mass"),
    ({"inertia": [0.01, 0.01]}, "inertia"),
    ({"inertia": [0.01, 0.01, 0.05]}, "inertia"),
    ({"rotor_speed_min": 900.0}, "rotor_speed_min"),
    ({"motor_time_constant": 0.0}, "motor_time_constant"),
    ({"motor_time_constant_scale": -1.0}, "motor_time_constant_scale"),
    ({"linear_drag": [0.1, -0.1, 0.0]}, "linear_drag"),
    ({"thrust_coefficient": 1e-7}, "thrust_coefficient"),
    ({"gravity": float("nan")}, "gravity"),
    ({"mass": "heavy"}, "mass"),
])
def test_load_errors_name_the_field(tmp_path, override, field):
    data = load_vehicle().to_dict()
    data.update(override)
    path = tmp_path / "v.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ValueError, match=field) as exc:
        load_vehicle(str(path))
    assert str(path) in str(exc.value)


def test_unknown_key_and_layout_list_the_valid_ones(tmp_path):
    path = tmp_path / "v.yaml"
    path.write_text("mass: 1.5\nmasss: 2.0\n")
    with pytest.raises(ValueError, match="masss") as exc:
        load_vehicle(str(path))
    assert "thrust_coefficient" in str(exc.value)
    with pytest.raises(ValueError, match=r"rotor_layout.*\['\+', 'x'\]"):
        load_vehicle(rotor_layout="h")


def test_missing_keys_take_defaults(tmp_path):
    path = tmp_path / "v.yaml"
    path.write_text("mass: 1.2  # kg\n")
    p = load_vehicle(str(path))
    assert p.mass == 1.2 and p.arm_length == VehicleParams().arm_length


def test_x_layout_geometry_and_signs():
    p = VehicleParams(rotor_layout="x")
    pos = rotor_positions(p)
    l = p.arm_length / math.sqrt(2.0)
    np.testing.assert_allclose(pos[:, :2], [[l, l], [-l, l], [-l, -l], [l, -l]], atol=1e-12)
    a = allocation_matrix(p)
    # More thrust on the left (+y) rotors 1, 2 rolls right-hand about +x.
    assert a[1, 0] > 0 and a[1, 1] > 0 and a[1, 2] < 0 and a[1, 3] < 0
    # More thrust on the rear rotors 2, 3 pitches nose down, i.e. +y torque in FLU.
    assert a[2, 1] > 0 and a[2, 2] > 0 and a[2, 0] < 0 and a[2, 3] < 0
    # Counter-clockwise rotors 1, 3 push the airframe clockwise (negative yaw).
    assert a[3, 0] < 0 and a[3, 2] < 0 and a[3, 1] > 0 and a[3, 3] > 0
    assert net_rotor_speed([1.0, 0.0, 0.0, 0.0]) == 1.0
    assert net_rotor_speed([0.0, 1.0, 0.0, 0.0]) == -1.0
    assert net_rotor_speed([0.0, 0.0, 1.0, 0.0]) == 1.0


@pytest.mark.parametrize("layout", sorted(ROTOR_LAYOUTS))
def test_mix_inverts_allocation_inside_limits(layout):
    p = VehicleParams(rotor_layout=layout)
    rng = np.random.default_rng(7)
    for _ in range(50):
        thrust = rng.uniform(0.8, 1.2) * p.hover_thrust
        torque = rng.uniform(-1, 1, 3) * (0.3, 0.3, 0.05)
        speeds, saturated = mix(p, thrust, torque)
        assert not saturated
        t, tau = rotor_wrench(p, speeds)
        assert t == pytest.approx(thrust, rel=1e-12)
        np.testing.assert_allclose(tau, torque, atol=1e-12)


def test_mix_thrust_never_exceeds_max_and_stays_in_rotor_range():
    p = VehicleParams()
    speeds, saturated = mix(p, 10.0 * p.max_thrust, (0.0, 0.0, 0.0))
    assert saturated
    assert rotor_wrench(p, speeds)[0] <= p.max_thrust * (1 + 1e-12)
    speeds, saturated = mix(p, -5.0, (0.0, 0.0, 0.0))
    assert saturated and np.allclose(speeds, p.rotor_speed_min)
    rng = np.random.default_rng(11)
    for _ in range(200):
        speeds, _ = mix(p, rng.uniform(-10, 60), rng.normal(0, 2, 3))
        assert np.all(speeds >= p.rotor_speed_min - 1e-9) and np.all(speeds <= p.rotor_speed_max + 1e-9)


def test_mix_priorities_roll_pitch_then_thrust_then_yaw():
    p = VehicleParams()
    # Full thrust plus a roll request: roll torque is delivered, thrust gives way.
    speeds, saturated = mix(p, p.max_thrust, (0.8, 0.0, 0.0))
    t, tau = rotor_wrench(p, speeds)
    assert saturated
    assert tau[0] == pytest.approx(0.8, rel=1e-9)
    assert t < p.max_thrust
    # Roll plus an impossible yaw request at hover: roll and thrust kept, yaw reduced.
    speeds, saturated = mix(p, p.hover_thrust, (0.5, 0.0, 5.0))
    t, tau = rotor_wrench(p, speeds)
    assert saturated
    assert tau[0] == pytest.approx(0.5, rel=1e-9)
    assert t == pytest.approx(p.hover_thrust, rel=1e-9)
    assert 0.0 < tau[2] < 5.0
    # Roll beyond authority is scaled, not turned into a wrong-direction torque.
    speeds, saturated = mix(p, p.hover_thrust, (50.0, 25.0, 0.0))
    t, tau = rotor_wrench(p, speeds)
    assert saturated
    assert tau[0] / tau[1] == pytest.approx(2.0, rel=1e-9)


def test_mix_rejects_non_finite():
    with pytest.raises(ValueError):
        mix(VehicleParams(), float("inf"), (0.0, 0.0, 0.0))
