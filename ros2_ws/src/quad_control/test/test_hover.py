"""Each controller brings the vehicle from a 1 m offset to hover on the plant core."""
import numpy as np
import pytest

from quad_control.closed_loop import fly
from quad_control.references import Hover
from quad_control.registry import CONTROLLERS, make_controller
from quad_sim.dynamics import Simulator
from quad_sim.state import QuadState
from quad_sim.vehicle import hover_rotor_speed, load_vehicle

TARGET = np.array([0.0, 0.0, 3.0])


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
@pytest.mark.parametrize("offset", [(1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, 1.0),
                                    (0.6, 0.6, -0.52915026)])
def test_offset_to_hover(name, offset):
    # Uncertain plant: the controllers' nominal model is 10 % light and 15 % low on inertia.
    vehicle = load_vehicle(mass_scale=1.1, inertia_scale=1.15)
    start = QuadState.at_rest(TARGET + np.array(offset), 0.0, [hover_rotor_speed(vehicle)] * 4)
    sim = Simulator(vehicle, initial_state=start)
    log = fly(sim, make_controller(name, vehicle), Hover(TARGET), 8.0)
    assert not log.crashed
    err = np.linalg.norm(log.error, axis=1)
    assert err[0] == pytest.approx(1.0, abs=1e-6)
    last = log.t >= 6.0
    assert err[last].max() < 0.05, f"{name} did not settle: {err[last].max():.3f} m"
    assert np.abs(log.velocity[-1]).max() < 0.05
    # Converging, not overshooting wildly on the way. The tilt set-point is limited to 0.6 rad;
    # the tuned attitude loops overshoot it by up to ~0.13 rad in this 1 m step, still far
    # from the plant's 80 deg crash limit.
    assert err.max() < 1.3
    assert np.abs(log.euler[:, :2]).max() < 0.8


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_yaw_turn_through_pi(name):
    """Yaw references across +-pi take the short way (no full turn)."""
    vehicle = load_vehicle()
    start = QuadState.at_rest(TARGET, 3.0, [hover_rotor_speed(vehicle)] * 4)
    sim = Simulator(vehicle, initial_state=start)
    log = fly(sim, make_controller(name, vehicle), Hover(TARGET, yaw=-3.0), 6.0)
    assert not log.crashed
    yaw = np.unwrap(log.euler[:, 2])
    short_way = 3.0 + (2.0 * np.pi - 6.0)      # -3.0 reached through +pi: +0.28 rad
    assert yaw.min() > 2.95                    # never starts down the long way (-6 rad)
    assert yaw[-1] == pytest.approx(short_way, abs=0.03)
    assert np.linalg.norm(log.error[-1]) < 0.05
