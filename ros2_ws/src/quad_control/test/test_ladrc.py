"""LADRC building blocks (eqs. 29-38) and the observer in closed loop with the plant."""
import math

import numpy as np
import pytest

from quad_control.closed_loop import fly
from quad_control.ladrc import (FULL_ORDER_ESO, ExtendedStateObserver, LADRCConfig,
                                TrackingDifferentiator, current_observer_gain, fal, fhan, leso_gains)
from quad_control.references import Hover, Step
from quad_control.registry import make_controller
from quad_sim.disturbance import DisturbanceSchedule, Pulse
from quad_sim.dynamics import Simulator
from quad_sim.state import QuadState
from quad_sim.vehicle import hover_rotor_speed, load_vehicle

DT = 1.0 / 250.0


def test_bandwidth_parametrisation_eq35():
    np.testing.assert_allclose(leso_gains(10.0), [30.0, 300.0, 1000.0])
    # The continuous error dynamics have the triple pole -w_o.
    w = 7.0
    b1, b2, b3 = leso_gains(w)
    m = np.array([[-b1, 1, 0], [-b2, 0, 1], [-b3, 0, 0]])
    np.testing.assert_allclose(np.poly(m), np.poly([-w, -w, -w]), rtol=1e-9)


@pytest.mark.parametrize("method", ["zoh_current", "zoh"])
@pytest.mark.parametrize("omega_o", [5.0, 50.0, 400.0, 1500.0])
def test_discrete_poles_are_exact_image_of_minus_omega_o(method, omega_o):
    eso = ExtendedStateObserver([omega_o], [1.0], DT, method)
    expected = np.poly([math.exp(-omega_o * DT)] * 3)
    np.testing.assert_allclose(np.poly(eso.error_poles()[0]), expected, atol=1e-8)
    assert np.abs(eso.error_poles()).max() < 1.0


def test_euler_observer_poles_and_instability_at_high_bandwidth():
    ok = ExtendedStateObserver([100.0], [1.0], DT, "euler")
    np.testing.assert_allclose(np.sort(ok.error_poles()[0].real), [1 - 100 * DT] * 3, atol=1e-3)
    bad = ExtendedStateObserver([600.0], [1.0], DT, "euler")      # w_o dt = 2.4 > 2
    assert np.abs(bad.error_poles()).max() > 1.0


def test_current_observer_gain_closed_form():
    """Ackermann gain equals the known closed form of the current discrete ESO."""
    w = 60.0
    beta = math.exp(-w * DT)
    phi = np.array([[1, DT, DT * DT / 2], [0, 1, DT], [0, 0, 1]])
    expected = [1 - beta ** 3, 1.5 * (1 - beta) ** 2 * (1 + beta) / DT, (1 - beta) ** 3 / DT ** 2]
    np.testing.assert_allclose(current_observer_gain(phi, beta), expected, rtol=1e-9)


def observe_double_integrator(method, u_of_k, d=-3.0, b0=2.0, x0=((0.5, 0.0), (-1.0, 0.3)),
                              steps=600, order="full"):
    """Run an ESO on y'' = d + b0 u (two channels, exact ZOH plant); returns (z, x)."""
    eso = ExtendedStateObserver([40.0, 40.0], [b0, b0], DT, method, order)
    x = np.array(x0, dtype=float)                      # rows: (y, y') per channel
    for k in range(steps):
        u = np.asarray(u_of_k(k), dtype=float)
        eso.observe(x[:, 0], x[:, 1] if k == 0 or order == "reduced" else None)
        eso.commit(u)
        acc = d + b0 * u
        x = np.column_stack([x[:, 0] + DT * x[:, 1] + 0.5 * DT * DT * acc, x[:, 1] + DT * acc])
    return eso.observe(x[:, 0], x[:, 1] if order == "reduced" else None), x


@pytest.mark.parametrize("method", ["zoh_current", "euler"])
def test_eso_estimates_constant_disturbance_of_double_integrator(method):
    """y'' = d + b0 u with a constant d and a moving output: z -> (y, y', d)."""
    z, x = observe_double_integrator(method, lambda k: [math.sin(0.01 * k), 0.2])
    # Forward Euler misplaces a varying input by part of a sample (about 1 % here).
    exact = method == "zoh_current"
    np.testing.assert_allclose(z[:, 2], [-3.0, -3.0], rtol=1e-3 if exact else 2e-2)
    np.testing.assert_allclose(z[:, 1], x[:, 1], atol=1e-3 if exact else 5e-2)


def test_reduced_order_observer_estimates_rate_and_disturbance_from_the_measured_rate():
    """Fed the measured y', the second-order observer recovers d exactly (ZOH plant) with both
    error poles at exp(-w_o dt), and passes y through as z1."""
    z, x = observe_double_integrator("zoh_current", lambda k: [math.sin(0.01 * k), 0.2],
                                     order="reduced")
    np.testing.assert_allclose(z[:, 2], [-3.0, -3.0], rtol=1e-3)
    np.testing.assert_allclose(z[:, 1], x[:, 1], atol=1e-9)
    np.testing.assert_array_equal(z[:, 0], x[:, 0])
    eso = ExtendedStateObserver([40.0, 90.0], [1.0, 1.0], DT, "zoh_current", "reduced")
    poles = eso.error_poles()
    assert poles.shape == (2, 2)
    np.testing.assert_allclose(poles, np.exp(-np.array([[40.0] * 2, [90.0] * 2]) * DT), rtol=1e-4)
    with pytest.raises(ValueError, match="measured rate"):
        eso.observe([0.0, 0.0])
        eso.observe([0.0, 0.0])
    with pytest.raises(ValueError, match="zoh_current"):
        ExtendedStateObserver([40.0], [1.0], DT, "euler", "reduced")
    with pytest.raises(ValueError, match="eso_order"):
        LADRCConfig(eso_order="half")
    # The default order is the reduced one: another discretisation asks for the full order.
    with pytest.raises(ValueError, match="for eso_order 'full'"):
        LADRCConfig(eso_discretisation="euler")
    assert LADRCConfig(eso_order="full", eso_discretisation="euler").eso_order == "full"


def test_held_measurement_observer_is_biased_by_the_output_rate():
    """The exactly discretised continuous LESO sees a measurement half a sample old: right at
    rest, but its z3 is off in proportion to y' (why "zoh_current" is the default)."""
    balance = [1.5, 1.5]                               # b0 u = -d: the output does not accelerate
    at_rest, _ = observe_double_integrator("zoh", lambda k: balance, x0=((0.5, 0.0), (-1.0, 0.0)))
    np.testing.assert_allclose(at_rest[:, 2], [-3.0, -3.0], rtol=1e-6)
    moving, _ = observe_double_integrator("zoh", lambda k: balance, x0=((0.0, 2.0), (0.0, -4.0)))
    bias = moving[:, 2] + 3.0
    assert np.all(np.abs(bias) > 0.05)
    assert bias[1] / bias[0] == pytest.approx(-2.0, rel=1e-3)   # linear in the rate
    current, _ = observe_double_integrator("zoh_current", lambda k: balance,
                                           x0=((0.0, 2.0), (0.0, -4.0)))
    np.testing.assert_allclose(current[:, 2], [-3.0, -3.0], rtol=1e-6)


def test_unknown_discretisation_and_input_list_valid():
    with pytest.raises(ValueError) as exc:
        LADRCConfig(eso_discretisation="tustin")
    assert "zoh_current" in str(exc.value)
    with pytest.raises(ValueError) as exc:
        LADRCConfig(eso_position_input="rotor")
    assert "setpoint" in str(exc.value) and "thrust" in str(exc.value)


def test_fal_eq30():
    delta = 0.1
    assert fal(0.05, 0.5, delta) == pytest.approx(0.05 / delta ** 0.5)
    assert fal(-0.4, 0.5, delta) == pytest.approx(-(0.4 ** 0.5))
    # Continuous at |e| = delta and odd.
    assert fal(delta, 0.5, delta) == pytest.approx(delta ** 0.5)
    assert fal(delta * (1 + 1e-9), 0.5, delta) == pytest.approx(delta ** 0.5, rel=1e-6)
    np.testing.assert_allclose(fal(np.array([-0.3, 0.3]), 0.5, delta), [-(0.3 ** 0.5), 0.3 ** 0.5])


def test_fhan_drives_to_origin_without_overshoot():
    """fhan is the time-optimal feedback of a double integrator with |x''| <= r."""
    r, h = 50.0, DT
    x1, x2 = 1.0, 0.0
    trace = []
    for _ in range(1000):
        a = float(fhan(x1, x2, r, h))
        assert abs(a) <= r + 1e-9
        x1, x2 = x1 + h * x2, x2 + h * a
        trace.append(x1)
    assert abs(x1) < 1e-4 and abs(x2) < 1e-3
    assert min(trace) > -1e-3          # no overshoot
    # Time-optimal bang-bang from rest: 2 sqrt(d / r) = 0.28 s; allow the discrete tail.
    reached = next(i for i, v in enumerate(trace) if abs(v) < 0.01) * h
    assert reached < 0.4


def test_tracking_differentiator_follows_a_sine_and_its_derivative():
    td = TrackingDifferentiator(np.array([200.0]), DT, 2 * DT)
    t = np.arange(0, 4, DT)
    v1, v2 = [], []
    for tk in t:
        a, b, _ = td.update(np.array([math.sin(2 * tk)]))
        v1.append(a[0])
        v2.append(b[0])
    late = t > 1.0
    # TD lag of a few samples -> compare against the signal itself with a loose bound.
    assert np.abs(np.array(v1)[late] - np.sin(2 * t[late])).max() < 0.05
    assert np.abs(np.array(v2)[late] - 2 * np.cos(2 * t[late])).max() < 0.15


#: Each observer order with its own tuned gains.
ORDERS = {"reduced": {}, "full": FULL_ORDER_ESO}


@pytest.mark.parametrize("order", sorted(ORDERS))
def test_leso_estimates_constant_torque_disturbance_in_closed_loop(order):
    """At hover on the plant core, J0 z3 converges to a constant disturbance torque (within 5 %)."""
    vehicle = load_vehicle()
    torque = np.array([0.3, -0.25, 0.06])
    schedule = DisturbanceSchedule([Pulse(start=0.5, duration=100.0, torque=tuple(torque))])
    start = QuadState.at_rest((0.0, 0.0, 3.0), 0.0, [hover_rotor_speed(vehicle)] * 4)
    sim = Simulator(vehicle, disturbances=schedule, initial_state=start)
    controller = make_controller("ladrc", vehicle, config=dict(ORDERS[order]))
    log = fly(sim, controller, Hover((0.0, 0.0, 3.0)), 5.0)
    assert not log.crashed
    estimate = controller.disturbance_torque_estimate()
    np.testing.assert_allclose(estimate, torque, rtol=0.05)
    # ...and the vehicle holds its position while compensating.
    assert np.linalg.norm(log.error[-1]) < 0.03


@pytest.mark.parametrize("order", sorted(ORDERS))
def test_leso_estimates_the_unknown_extra_mass(order):
    """The altitude observer sees the 10 % heavier plant as a downward force of 0.1 m0 g."""
    vehicle = load_vehicle(mass_scale=1.1)
    start = QuadState.at_rest((0.0, 0.0, 3.0), 0.0, [hover_rotor_speed(vehicle)] * 4)
    controller = make_controller("ladrc", vehicle, config=dict(ORDERS[order]))
    fly(Simulator(vehicle, initial_state=start), controller, Hover((0.0, 0.0, 3.0)), 4.0)
    # f = (true acceleration 0) - (nominal-model acceleration T / m0 - g) with T = 1.1 m0 g.
    expected = vehicle.mass * vehicle.gravity * (1.0 - 1.1)
    assert controller.disturbance_force_estimate()[2] == pytest.approx(expected, rel=0.05)


@pytest.mark.parametrize("options", [{"td_enabled": True}, {"nlsef_enabled": True},
                                     {"td_enabled": True, "nlsef_enabled": True},
                                     {"eso_order": "full"},
                                     {"eso_order": "full", "eso_discretisation": "zoh"},
                                     {"eso_order": "full", "eso_discretisation": "euler"},
                                     {"eso_actuator_lag": False},
                                     {"eso_position_input": "setpoint"}])
def test_options_fly_a_step(options):
    vehicle = load_vehicle()
    start = QuadState.at_rest((0.0, 0.0, 3.0), 0.0, [hover_rotor_speed(vehicle)] * 4)
    sim = Simulator(vehicle, initial_state=start)
    ref = Step((0.0, 0.0, 3.0), (0.5, -0.5, 3.5), step_time=0.5, duration=7.0)
    log = fly(sim, make_controller("ladrc", vehicle, config=options), ref, ref.duration)
    assert not log.crashed
    # Every option converges; the defaults are tuned for the default options, so some of
    # the alternatives settle more slowly.
    assert np.linalg.norm(log.error[-1]) < 0.1
    assert np.linalg.norm(log.error[-250:], axis=1).max() < 0.15


def test_tracking_differentiator_softens_the_step():
    """With the TD the commanded tilt after a set-point step is smaller (shaped reference)."""
    vehicle = load_vehicle()
    ref = Step((0.0, 0.0, 3.0), (1.0, 0.0, 3.0), step_time=0.2, duration=2.0)
    tilts = {}
    for td in (False, True):
        start = QuadState.at_rest((0.0, 0.0, 3.0), 0.0, [hover_rotor_speed(vehicle)] * 4)
        log = fly(Simulator(vehicle, initial_state=start),
                  make_controller("ladrc", vehicle, config={"td_enabled": td, "td_r_pos": 1.0}),
                  ref, ref.duration)
        tilts[td] = np.abs(log.euler[:, 1]).max()
    assert tilts[True] < 0.5 * tilts[False]


_CLOSED_LOOP = '''
import sys
import numpy as np
from quad_control.ladrc import LADRCConfig, LADRCController
from quad_control.references import Spiral, SpiralConfig
from quad_sim.dynamics import Simulator
from quad_sim.state import QuadState
from quad_sim.vehicle import hover_rotor_speed, load_vehicle
p = load_vehicle()
rows = []
for options in ({}, {"nlsef_enabled": True, "td_enabled": True},
                {"eso_order": "full", "eso_discretisation": "euler"}, {"eso_order": "full"}):
    ref = Spiral(SpiralConfig(duration=20.0))
    sim = Simulator(p, initial_state=QuadState.at_rest(ref.start, 0.0, [hover_rotor_speed(p)] * 4))
    ctrl = LADRCController(p, LADRCConfig(**options))
    for k in range(400):
        cmd = ctrl.update(k * 0.004, sim.state, ref(k * 0.004))
        sim.step(cmd, 0.004)
        rows.append([cmd.thrust, *cmd.torque, *ctrl.attitude_loop.eso.z.reshape(-1)])
np.save(sys.argv[1], np.array(rows))
'''


def test_compiled_observer_and_feedback_match_the_interpreted_code(tmp_path):
    """numba compiles the ESO step and the state-error feedback without fast-math."""
    from quad_sim.testing import compiled_and_interpreted

    compiled, interpreted = compiled_and_interpreted(_CLOSED_LOOP, tmp_path)
    assert compiled.shape == (1600, 13) and np.all(np.isfinite(compiled))
    assert np.array_equal(compiled, interpreted)


@pytest.mark.parametrize("options", [{}, {"nlsef_enabled": True},
                                     {"eso_order": "full", "eso_discretisation": "euler"},
                                     {"eso_order": "full"},
                                     {"eso_order": "full", "nlsef_enabled": True},
                                     {"eso_order": "full", "eso_discretisation": "zoh",
                                      "eso_position_input": "setpoint"},
                                     {"eso_position_input": "setpoint"},
                                     {"eso_actuator_lag": False}])
def test_compiled_cascade_step_equals_the_step_by_step_laws(options):
    """LADRC's one-call compiled step gives the same bits as the generic cascade's laws."""
    from quad_control.ladrc import LADRCController
    from quad_control.references import Spiral, SpiralConfig

    p = load_vehicle()
    ref = Spiral(SpiralConfig(duration=20.0))
    runs = []
    for compiled in (True, False):
        sim = Simulator(p, initial_state=QuadState.at_rest(ref.start, 0.0, [hover_rotor_speed(p)] * 4))
        ctrl = LADRCController(p, LADRCConfig(**options))
        if not compiled:
            ctrl._compiled = None
        rows = []
        for k in range(300):
            cmd = ctrl.update(k * DT, sim.state, ref(k * DT))
            sim.step(cmd, DT)
            rows.append([cmd.thrust, *cmd.torque, *ctrl.position_loop.eso.z.reshape(-1),
                         *ctrl.attitude_loop.eso.z.reshape(-1)])
        runs.append(np.array(rows))
    assert np.array_equal(runs[0], runs[1])
