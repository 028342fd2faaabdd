"""Conformance of every registered controller to the Controller interface."""
import math

import numpy as np
import pytest

from quad_control.base import Controller, Reference
from quad_control.registry import CONFIGS, CONTROLLERS, make_controller
from quad_sim.state import QuadState, WrenchCommand, quaternion_from_euler
from quad_sim.vehicle import load_vehicle

NAMES = sorted(CONTROLLERS)
VEHICLE = load_vehicle()


def random_state(rng):
    euler = rng.uniform(-0.3, 0.3, 3)
    return QuadState(position=rng.uniform(-2, 2, 3) + [0, 0, 3], velocity=rng.uniform(-1, 1, 3),
                     quaternion=quaternion_from_euler(*euler),
                     angular_velocity=rng.uniform(-1, 1, 3), rotor_speeds=np.full(4, 550.0))


def random_reference(rng):
    return Reference(position=rng.uniform(-2, 2, 3) + [0, 0, 3], velocity=rng.uniform(-1, 1, 3),
                     acceleration=rng.uniform(-1, 1, 3), yaw=rng.uniform(-3, 3),
                     yaw_rate=rng.uniform(-0.5, 0.5))


def run(controller, inputs):
    return [controller.update(0.004 * k, s, r).as_array() for k, (s, r) in enumerate(inputs)]


def inputs_for(seed, n=40):
    rng = np.random.default_rng(seed)
    return [(random_state(rng), random_reference(rng)) for _ in range(n)]


def test_registry_names():
    assert NAMES == ["ladrc", "lqr", "pid"]
    assert set(CONFIGS) == set(CONTROLLERS)


def test_unknown_controller_lists_valid_names():
    with pytest.raises(ValueError) as exc:
        make_controller("mpc", VEHICLE)
    for name in NAMES:
        assert name in str(exc.value)


@pytest.mark.parametrize("name", NAMES)
def test_unknown_config_field_lists_valid_ones(name):
    with pytest.raises(ValueError) as exc:
        make_controller(name, VEHICLE, config={"not_a_gain": 1.0})
    assert "not_a_gain" in str(exc.value) and "max_tilt" in str(exc.value)


@pytest.mark.parametrize("name", NAMES)
def test_invalid_rate_and_gain_rejected(name):
    with pytest.raises(ValueError):
        make_controller(name, VEHICLE, rate_hz=0.0)
    with pytest.raises(ValueError):
        make_controller(name, VEHICLE, config={"max_tilt": 2.0})


@pytest.mark.parametrize("name", NAMES)
def test_commands_are_finite_wrenches(name):
    controller = make_controller(name, VEHICLE)
    assert isinstance(controller, Controller)
    assert controller.rate_hz == 250.0
    for s, r in inputs_for(1):
        cmd = controller.update(0.0, s, r)
        assert isinstance(cmd, WrenchCommand)
        assert cmd.as_array().shape == (4,)
        assert cmd.is_finite()
        assert 0.0 < cmd.thrust <= VEHICLE.max_thrust


@pytest.mark.parametrize("name", NAMES)
def test_reset_clears_state(name):
    inputs = inputs_for(2)
    fresh = run(make_controller(name, VEHICLE), inputs)
    used = make_controller(name, VEHICLE)
    run(used, inputs_for(3))            # build up integrators / observers / filters
    used.reset()
    np.testing.assert_array_equal(run(used, inputs), fresh)


@pytest.mark.parametrize("name", NAMES)
def test_same_inputs_same_outputs(name):
    inputs = inputs_for(4)
    np.testing.assert_array_equal(run(make_controller(name, VEHICLE), inputs),
                                  run(make_controller(name, VEHICLE), inputs))


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("field", ["position", "velocity", "quaternion", "angular_velocity"])
def test_nan_state_gives_safe_command_and_leaves_state_alone(name, field):
    inputs = inputs_for(5, n=20)
    reference = make_controller(name, VEHICLE)
    expected = run(reference, inputs)
    controller = make_controller(name, VEHICLE)
    out = run(controller, inputs[:10])
    bad = inputs[10][0].copy()
    value = getattr(bad, field)
    value[1] = math.nan
    cmd = controller.update(0.04, bad, inputs[10][1])
    assert cmd.is_finite()
    assert cmd.thrust == pytest.approx(VEHICLE.hover_thrust)
    assert cmd.torque == (0.0, 0.0, 0.0)
    assert controller.invalid_inputs == 1
    out += run(controller, inputs[10:])
    np.testing.assert_array_equal(out, expected)


@pytest.mark.parametrize("name", NAMES)
def test_nonfinite_reference_gives_safe_command(name):
    controller = make_controller(name, VEHICLE)
    s, _ = inputs_for(6, n=1)[0]
    cmd = controller.update(0.0, s, Reference(position=[0.0, math.inf, 1.0]))
    assert cmd.is_finite() and cmd.thrust == pytest.approx(VEHICLE.hover_thrust)


@pytest.mark.parametrize("name", NAMES)
def test_uses_nominal_parameters_only(name):
    """Model uncertainty scales must not leak into the controller (it cannot know them)."""
    inputs = inputs_for(7)
    uncertain = VEHICLE.replace(mass_scale=1.3, inertia_scale=0.8)
    np.testing.assert_array_equal(run(make_controller(name, uncertain), inputs),
                                  run(make_controller(name, VEHICLE), inputs))


@pytest.mark.parametrize("name", NAMES)
def test_level_hover_at_reference_commands_hover(name):
    controller = make_controller(name, VEHICLE)
    state = QuadState.at_rest((1.0, 2.0, 3.0), 0.3)
    cmd = controller.update(0.0, state, Reference(position=[1.0, 2.0, 3.0], yaw=0.3))
    assert cmd.thrust == pytest.approx(VEHICLE.hover_thrust, rel=1e-9)
    np.testing.assert_allclose(cmd.torque, 0.0, atol=1e-12)
