import math

import numpy as np
import pytest

from quad_sim.disturbance import DisturbanceSchedule, Pulse
from quad_sim.dynamics import PlantConfig, Simulator, state_derivative
from quad_sim.state import QuadState, WrenchCommand, quaternion_from_euler
from quad_sim.vehicle import (VehicleParams, hover_rotor_speed, load_vehicle,
                              net_rotor_speed, rotor_wrench)

AIR = PlantConfig(ground=False, max_tilt=math.pi, max_body_rate=1e6)


def hover_state(p, z=3.0, yaw=0.0):
    return QuadState.at_rest((0.0, 0.0, z), yaw, rotor_speeds=[hover_rotor_speed(p)] * 4)


def test_free_fall_accelerates_at_g():
    p = VehicleParams(rotor_speed_min=0.0, linear_drag=(0.0, 0.0, 0.0))
    sim = Simulator(p, AIR, initial_state=QuadState.at_rest((0.0, 0.0, 100.0)))
    for _ in range(250):
        sim.step(WrenchCommand(0.0), 0.004)
    s = sim.state
    assert sim.time == pytest.approx(1.0)
    assert s.position[2] == pytest.approx(100.0 - 0.5 * p.gravity, abs=1e-9)
    assert s.velocity[2] == pytest.approx(-p.gravity, abs=1e-9)
    np.testing.assert_allclose(s.position[:2], 0.0, atol=1e-12)


def test_hover_thrust_holds_position():
    p = load_vehicle()
    sim = Simulator(p, initial_state=hover_state(p, yaw=0.4))
    for _ in range(1250):
        info = sim.step(WrenchCommand(p.hover_thrust), 0.004)
    assert not info.saturated and not sim.crashed
    np.testing.assert_allclose(sim.state.position, [0.0, 0.0, 3.0], atol=1e-6)
    np.testing.assert_allclose(sim.state.euler(), [0.0, 0.0, 0.4], atol=1e-9)


def test_true_mass_differs_from_nominal_under_mass_scale():
    p = load_vehicle(mass_scale=1.25, linear_drag=(0.0, 0.0, 0.0))
    s0 = QuadState.at_rest((0, 0, 10.0), rotor_speeds=[math.sqrt(p.hover_thrust / (4 * p.thrust_coefficient))] * 4)
    sim = Simulator(p, AIR, initial_state=s0)
    for _ in range(125):
        sim.step(WrenchCommand(p.hover_thrust), 0.004)
    expected_acc = p.hover_thrust / p.true_mass - p.gravity
    assert sim.state.velocity[2] == pytest.approx(expected_acc * 0.5, rel=1e-6)


def _angular_momentum_world(p, s):
    j = np.diag(p.true_inertia)
    h_body = j @ s.angular_velocity + p.rotor_inertia * net_rotor_speed(s.rotor_speeds) * np.array([0, 0, 1.0])
    return s.rotation_matrix() @ h_body, j


def test_torque_free_spin_conserves_angular_momentum_with_rotors():
    p = VehicleParams(rotor_inertia=2e-4)
    rotors = np.array([700.0, 300.0, 650.0, 350.0])  # W = 700 rad/s: strong gyroscopic coupling
    s0 = QuadState(position=(0, 0, 50.0), quaternion=quaternion_from_euler(0.3, -0.2, 1.0),
                   angular_velocity=(1.5, -0.8, 2.0), rotor_speeds=rotors)
    # Cancel the rotors' aerodynamic torque so that no external torque acts on the system.
    _, tau_aero = rotor_wrench(p, rotors)
    sched = DisturbanceSchedule([Pulse(0.0, 10.0, torque=-tau_aero)])
    sim = Simulator(p, AIR, disturbances=sched, initial_state=s0)
    l0, j = _angular_momentum_world(p, s0)
    e0 = 0.5 * s0.angular_velocity @ j @ s0.angular_velocity
    rigid0 = s0.rotation_matrix() @ (j @ s0.angular_velocity)
    for _ in range(500):
        sim.step_rotors(rotors, 0.004)
    s = sim.state
    l1, _ = _angular_momentum_world(p, s)
    np.testing.assert_allclose(s.rotor_speeds, rotors)
    assert np.linalg.norm(l1 - l0) < 1e-9 * np.linalg.norm(l0)
    assert 0.5 * s.angular_velocity @ j @ s.angular_velocity == pytest.approx(e0, rel=1e-9)
    # Without the rotor term the rigid-body momentum alone is visibly not conserved.
    rigid1 = s.rotation_matrix() @ (j @ s.angular_velocity)
    assert np.linalg.norm(rigid1 - rigid0) > 1e-3 * np.linalg.norm(rigid0)


def test_rotor_spin_up_reaction_conserves_yaw_momentum():
    p = VehicleParams(rotor_inertia=2e-4, drag_coefficient=1e-12)
    hover = hover_rotor_speed(p)
    s0 = hover_state(p, z=50.0)
    sim = Simulator(p, AIR, initial_state=s0)
    target = np.array([hover + 100, hover - 100, hover + 100, hover - 100])
    for _ in range(50):
        sim.step_rotors(target, 0.004)
    s = sim.state
    total_z = p.true_inertia[2] * s.angular_velocity[2] + p.rotor_inertia * net_rotor_speed(s.rotor_speeds)
    assert net_rotor_speed(s.rotor_speeds) > 300.0
    # Only the (tiny) rotor drag torque acts, so yaw momentum stays near zero.
    assert abs(total_z) < 1e-3 * p.rotor_inertia * net_rotor_speed(s.rotor_speeds)


@pytest.mark.parametrize("layout", ["x", "+"])
def test_positive_roll_torque_follows_rep103(layout):
    p = load_vehicle(rotor_layout=layout)
    sim = Simulator(p, AIR, initial_state=hover_state(p))
    for _ in range(25):  # 0.1 s of +x torque
        sim.step(WrenchCommand(p.hover_thrust, (0.2, 0.0, 0.0)), 0.004)
    s = sim.state
    roll, pitch, yaw = s.euler()
    assert s.angular_velocity[0] > 0.0 and roll > 0.0
    r = s.rotation_matrix()
    assert r[2, 1] > 0.0  # body +y (left side) now points partly up
    for _ in range(50):
        sim.step(WrenchCommand(p.hover_thrust), 0.004)
    assert sim.state.velocity[1] < -0.01  # tilted thrust pushes toward -y
    # In the "+" layout a roll differential also changes W, so gyroscopic coupling leaks a
    # little pitch; it stays orders of magnitude below the roll.
    assert abs(pitch) < 1e-3 * roll and abs(sim.state.velocity[0]) < 1e-3 * abs(sim.state.velocity[1])


def test_state_derivative_signs():
    p = load_vehicle()
    w = hover_rotor_speed(p)
    s = QuadState(position=(0, 0, 2.0), quaternion=quaternion_from_euler(0.1, 0.0, 0.0),
                  rotor_speeds=[w] * 4)
    d = state_derivative(p, s, [w] * 4)
    assert d[4] < 0.0  # +roll tilts thrust toward -y
    d = state_derivative(p, hover_state(p), [w] * 4, force=(0, 0, 1.5), torque=(0.0, 0.37, 0.0))
    assert d[5] == pytest.approx(1.5 / p.true_mass)
    assert d[11] == pytest.approx(0.37 / p.true_inertia[1])


def _run_maneuver(rate_hz):
    p = load_vehicle(rotor_inertia=2e-4)
    cfg = PlantConfig(physics_rate_hz=rate_hz, ground=False, max_tilt=math.pi, max_body_rate=1e6)
    hover = hover_rotor_speed(p)
    sim = Simulator(p, cfg, initial_state=QuadState(position=(0, 0, 5.0), velocity=(1.0, -0.5, 0.2),
                                                    quaternion=quaternion_from_euler(0.2, -0.1, 0.5),
                                                    angular_velocity=(0.5, -1.0, 0.8),
                                                    rotor_speeds=[hover] * 4))
    for k in range(40):
        phase = 0.7 * k
        setpoints = hover + 150.0 * np.array([math.sin(phase), math.cos(phase),
                                              -math.sin(1.3 * phase), math.cos(0.4 * phase)])
        sim.step_rotors(setpoints, 0.008)
    return sim.state_vector()


def test_rk4_error_shrinks_at_fourth_order():
    ref = _run_maneuver(8000.0)
    errors = [np.linalg.norm(_run_maneuver(rate)[:13] - ref[:13]) for rate in (250.0, 500.0, 1000.0)]
    orders = [math.log2(errors[i] / errors[i + 1]) for i in range(2)]
    assert errors[-1] < 1e-6
    assert all(3.5 < o < 4.6 for o in orders), (errors, orders)


def test_thrust_command_above_max_is_limited():
    p = load_vehicle(linear_drag=(0.0, 0.0, 0.0))
    sim = Simulator(p, AIR, initial_state=hover_state(p))
    for _ in range(250):
        info = sim.step(WrenchCommand(5.0 * p.max_thrust), 0.004)
    assert info.saturated
    assert info.applied_thrust <= p.max_thrust * (1 + 1e-12)
    np.testing.assert_allclose(sim.state.rotor_speeds, p.rotor_speed_max, rtol=1e-6)
    before = sim.state.velocity[2]
    sim.step(WrenchCommand(5.0 * p.max_thrust), 0.1)
    acc = (sim.state.velocity[2] - before) / 0.1
    assert acc <= p.max_thrust / p.true_mass - p.gravity + 1e-9


def test_motor_lag_time_constant():
    p = load_vehicle()
    sim = Simulator(p, AIR, initial_state=hover_state(p))
    w0 = hover_rotor_speed(p)
    target = np.full(4, w0 + 100.0)
    sim.step_rotors(target, p.motor_time_constant)
    np.testing.assert_allclose(sim.state.rotor_speeds, w0 + 100.0 * (1 - math.exp(-1)), rtol=1e-8)
    instant = Simulator(p, PlantConfig(ground=False, motor_lag=False), initial_state=hover_state(p))
    instant.step_rotors(target, 0.001)
    np.testing.assert_array_equal(instant.state.rotor_speeds, target)



def test_motor_time_constant_scale_slows_the_true_rotors_only():
    # Motors 1.5x slower than the nominal model: after one nominal time constant the rotors
    # have covered 1 - exp(-1/1.5) of the step, and the controllers' nominal() model is unchanged.
    p = load_vehicle(motor_time_constant_scale=1.5)
    assert p.true_motor_time_constant == pytest.approx(1.5 * p.motor_time_constant)
    assert p.nominal().motor_time_constant_scale == 1.0
    assert p.nominal().motor_time_constant == p.motor_time_constant
    sim = Simulator(p, AIR, initial_state=hover_state(p))
    w0 = hover_rotor_speed(p)
    sim.step_rotors(np.full(4, w0 + 100.0), p.motor_time_constant)
    np.testing.assert_allclose(sim.state.rotor_speeds, w0 + 100.0 * (1 - math.exp(-1 / 1.5)),
                               rtol=1e-8)

def test_resting_on_ground_never_goes_below_zero_and_lifts_off():
    p = load_vehicle()
    sim = Simulator(p)
    assert sim.on_ground
    for thrust in (0.0, 0.9 * p.hover_thrust):
        for _ in range(200):
            sim.step(WrenchCommand(thrust, (0.05, -0.05, 0.01)), 0.004)
            assert sim.state.position[2] >= 0.0
    assert sim.on_ground and not sim.crashed
    np.testing.assert_array_equal(sim.state.velocity, 0.0)
    for _ in range(250):
        sim.step(WrenchCommand(1.3 * p.hover_thrust), 0.004)
    assert sim.state.position[2] > 0.5 and not sim.on_ground


def test_gentle_landing_rests_without_bounce():
    p = load_vehicle()
    s0 = hover_state(p, z=0.5)
    s0.velocity[:] = (0.3, 0.0, -1.0)
    sim = Simulator(p, initial_state=s0)
    zs = []
    for _ in range(500):
        sim.step(WrenchCommand(p.hover_thrust * 0.98), 0.004)
        zs.append(sim.state.position[2])
    assert min(zs) >= 0.0 and zs[-1] == 0.0 and not sim.crashed
    assert max(zs[len(zs) // 2:]) == 0.0  # stays down, no bounce


def test_hard_impact_crashes_and_latches_until_reset():
    p = load_vehicle()
    sim = Simulator(p, initial_state=hover_state(p, z=3.0))
    for _ in range(500):
        info = sim.step(WrenchCommand(0.0), 0.004)
    assert sim.crashed and info.crashed
    assert "impact" in sim.crash_reason
    assert sim.state.position[2] == 0.0
    info = sim.step(WrenchCommand(2 * p.hover_thrust), 0.004)
    assert info.crashed and np.all(info.rotor_setpoints == 0.0)  # motors cut after a crash
    sim.reset()
    assert not sim.crashed and sim.crash_reason == "" and sim.time == 0.0


def test_excess_tilt_and_rate_crash():
    p = load_vehicle()
    sim = Simulator(p, initial_state=hover_state(p, z=20.0))
    for _ in range(250):
        sim.step(WrenchCommand(p.hover_thrust, (1.0, 0.0, 0.0)), 0.004)
        if sim.crashed:
            break
    assert sim.crashed and "tilt" in sim.crash_reason
    fast = Simulator(p, PlantConfig(max_tilt=math.pi, max_body_rate=5.0), initial_state=hover_state(p, 20.0))
    for _ in range(250):
        fast.step(WrenchCommand(p.hover_thrust, (0.0, 0.0, 0.2)), 0.004)
    assert fast.crashed and "body rate" in fast.crash_reason


def _random_run(seed):
    p = load_vehicle(mass_scale=1.1)
    sched = DisturbanceSchedule([Pulse(0.2, 0.1, force=(0.5, 0, 0), torque=(0.1, -0.2, 0.05))])
    sim = Simulator(p, disturbances=sched, initial_state=hover_state(p))
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(150):
        cmd = WrenchCommand(p.hover_thrust * rng.uniform(0.9, 1.1), tuple(rng.normal(0, 0.05, 3)))
        sim.step(cmd, 0.004)
        out.append(sim.state_vector())
    return np.array(out)


def test_determinism_bit_identical():
    a, b = _random_run(5), _random_run(5)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, _random_run(6))


def test_schedule_applied_at_the_right_times():
    p = load_vehicle(linear_drag=(0.0, 0.0, 0.0))
    sched = DisturbanceSchedule([Pulse(0.1, 0.05, torque=(0.3, 0.0, 0.0))])
    sim = Simulator(p, AIR, disturbances=sched, initial_state=hover_state(p))
    active = []
    for _ in range(300):
        info = sim.step(WrenchCommand(p.hover_thrust), 0.001)
        active.append(info.disturbance_torque[0] != 0.0)
        if round(sim.time * 1000) == 99:
            assert abs(sim.state.angular_velocity[0]) < 1e-12
    idx = np.flatnonzero(active)
    assert idx[0] == 100 and idx[-1] == 149 and len(idx) == 50
    # Free rigid body (hover rotors, no gyroscopic rate yet): p = tau * T / Ixx.
    assert sim.state.angular_velocity[0] == pytest.approx(0.3 * 0.05 / p.true_inertia[0], rel=1e-3)
    # A 4 ms step half covered by a pulse reports the mean torque.
    sim2 = Simulator(p, AIR, disturbances=DisturbanceSchedule([Pulse(0.002, 0.05, torque=(0.3, 0, 0))]),
                     initial_state=hover_state(p))
    info = sim2.step(WrenchCommand(p.hover_thrust), 0.004)
    assert info.disturbance_torque[0] == pytest.approx(0.15)


def test_add_pulse_at_run_time_and_reset_semantics():
    p = load_vehicle()
    sim = Simulator(p, AIR, initial_state=hover_state(p))
    sim.step(WrenchCommand(p.hover_thrust), 0.1)
    pulse = sim.add_pulse(-1.0, 0.02, force=(0, 0, 3.0))
    assert pulse.start == pytest.approx(0.1)
    info = sim.step(WrenchCommand(p.hover_thrust), 0.02)
    np.testing.assert_allclose(info.disturbance_force, [0, 0, 3.0])
    assert sim.step(WrenchCommand(p.hover_thrust), 0.02).disturbance_force[2] == 0.0
    sim.reset()
    assert len(sim.injected) == 1
    sim.reset(clear_injected=True)
    assert len(sim.injected) == 0


def test_pulses_shorter_than_a_physics_step_are_refused():
    # Sampled at each physics step's midpoint, a shorter pulse would act for a whole step or not
    # at all, by where it starts (1 us at 10.1 ms fell between two samples: never applied).
    p = load_vehicle()
    sim = Simulator(p, AIR, initial_state=hover_state(p))
    with pytest.raises(ValueError, match=r"shorter than one physics step \(0.001 s at 1000 Hz\)"):
        sim.add_pulse(0.0101, 1e-6, torque=(0.5, 0, 0))
    with pytest.raises(ValueError, match="shorter than one physics step"):
        Simulator(p, PlantConfig(physics_rate_hz=500.0),
                  disturbances=DisturbanceSchedule([Pulse(0.1, 0.0015, torque=(0.3, 0, 0))]))
    # One step exactly acts for exactly one step.
    sim.add_pulse(0.0100, 0.001, torque=(0.4, 0, 0))
    sim.step(WrenchCommand(p.hover_thrust), 0.008)
    info = sim.step(WrenchCommand(p.hover_thrust), 0.004)
    assert info.disturbance_torque[0] == pytest.approx(0.1)     # 1 of the step's 4 ms


def test_small_angle_option_matches_only_near_level():
    p = load_vehicle()
    exact = PlantConfig(ground=False)
    approx = PlantConfig(ground=False, small_angle=True)
    w = hover_rotor_speed(p)

    def attitude_after(cfg, tilt):
        s0 = QuadState(position=(0, 0, 10.0), quaternion=quaternion_from_euler(tilt, tilt, 0.0),
                       angular_velocity=(0.02, 0.03, 0.05), rotor_speeds=[w] * 4)
        sim = Simulator(p, cfg, initial_state=s0)
        sim.step(WrenchCommand(p.hover_thrust), 0.2)
        return sim.state.euler()

    assert np.linalg.norm(attitude_after(exact, 0.01) - attitude_after(approx, 0.01)) < 5e-4
    assert np.linalg.norm(attitude_after(exact, 0.5) - attitude_after(approx, 0.5)) > 4e-3


def test_invalid_inputs_raise():
    p = load_vehicle()
    sim = Simulator(p)
    with pytest.raises(ValueError, match="multiple"):
        sim.step(WrenchCommand(p.hover_thrust), 0.0025)
    with pytest.raises(ValueError, match="finite"):
        sim.step(WrenchCommand(float("nan")), 0.004)
    with pytest.raises(ValueError, match="below the ground"):
        sim.reset(QuadState.at_rest((0, 0, -0.1)))
    with pytest.raises(ValueError, match="physics_rate_hz"):
        PlantConfig(physics_rate_hz=0.0)


_KERNEL_RUN = '''
import sys
import numpy as np
from quad_sim.disturbance import DisturbanceSchedule, Pulse
from quad_sim.dynamics import PlantConfig, Simulator
from quad_sim.state import QuadState, WrenchCommand
from quad_sim.vehicle import hover_rotor_speed, load_vehicle
p = load_vehicle()
pulses = DisturbanceSchedule([Pulse(0.3, 0.2, force=(0.5, 0.0, 0.0), torque=(0.02, -0.01, 0.0))])
rows = []
for config in (PlantConfig(), PlantConfig(small_angle=True), PlantConfig(motor_lag=False)):
    sim = Simulator(p, config, pulses, QuadState.at_rest((0.0, 0.0, 0.5), 0.3, [hover_rotor_speed(p)] * 4))
    for k in range(300):   # wobble, pulse, then throttle down until the ground is hit hard
        thrust = p.hover_thrust * (1.02 if k < 150 else 0.2)
        sim.step(WrenchCommand(thrust, (0.002 * np.sin(0.1 * k), 0.001, -0.0005)), 0.004)
        rows.append(sim.state_vector())
np.save(sys.argv[1], np.array(rows))
'''


def test_compiled_kernel_is_bit_identical_to_the_interpreted_one(tmp_path):
    """numba compiles the RK4 kernel without fast-math: the same IEEE arithmetic as Python."""
    from quad_sim.testing import compiled_and_interpreted

    compiled, interpreted = compiled_and_interpreted(_KERNEL_RUN, tmp_path)
    assert compiled.shape == (900, 17) and np.all(np.isfinite(compiled))
    assert np.array_equal(compiled, interpreted)
