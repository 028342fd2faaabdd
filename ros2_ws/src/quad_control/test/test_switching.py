"""Bumpless transfer: controller.initialize(t, state, reference, command) lets a law take over a
flight from another one (or from itself with new gains) without a jump in the command.

The bound, as the graph test uses it: at the switch step s the change of each command component
c (thrust N; torque x, y, z N*m), J_c = |u_s,c - u_(s-1),c|, must not exceed the largest per-step
change of the outgoing controller over the 50 steps (0.2 s) before, R_c =
max_(s-50 < k < s) |u_k,c - u_(k-1),c|. Switching by a plain reset breaks it by orders of
magnitude, which the same check shows.
"""
import itertools

import numpy as np
import pytest

from quad_control.ladrc import FULL_ORDER_ESO
from quad_control.references import Spiral, SpiralConfig
from quad_control.registry import CONTROLLERS, make_controller
from quad_sim.disturbance import load_paper_schedule
from quad_sim.dynamics import Simulator
from quad_sim.state import QuadState, WrenchCommand
from quad_sim.vehicle import hover_rotor_speed, load_vehicle

VEHICLE = load_vehicle(mass_scale=1.1, inertia_scale=1.15)   # the paper scenario's model error
REFERENCE = Spiral(SpiralConfig(duration=20.0, ramp_time=2.0))
RATE, WINDOW = 250.0, 50


def fly_with_switch(first, second, switch_s=6.0, steps=1700, config=None, bumpless=True):
    """Commands (steps, 4) of a spiral flown by `first`, handed over to `second` at `switch_s`."""
    start = QuadState.at_rest(REFERENCE(0.0).position, 0.0, (hover_rotor_speed(VEHICLE),) * 4)
    sim = Simulator(VEHICLE, disturbances=load_paper_schedule(), initial_state=start)
    controller = make_controller(first, VEHICLE.nominal(), RATE)
    commands, last = [], None
    switch_step = int(switch_s * RATE)
    for k in range(steps):
        t, state = sim.time, sim.state
        reference = REFERENCE(t)
        if k == switch_step:
            controller = make_controller(second, VEHICLE.nominal(), RATE, config)
            if bumpless:
                controller.initialize(t, state, reference, last)
        last = controller.update(t, state, reference)
        commands.append(last.as_array())
        sim.step(last, 1.0 / RATE)
        assert not sim.crashed
    return np.array(commands), switch_step


def jump_and_bound(commands, s):
    change = np.abs(np.diff(commands, axis=0))      # change[k - 1] = |u_k - u_(k-1)|
    return change[s - 1], change[s - 1 - WINDOW:s - 1].max(axis=0)


@pytest.mark.parametrize('first, second', list(itertools.permutations(sorted(CONTROLLERS), 2)))
def test_switching_law_in_flight_does_not_jump(first, second):
    commands, s = fly_with_switch(first, second)
    jump, bound = jump_and_bound(commands, s)
    assert np.all(jump <= bound), f'{first} -> {second}: jump {jump} > one step of {first} {bound}'
    # In fact the first answer of the new law is the last command again (to rounding): the
    # integrators and observers took up the whole difference, none of their bounds was hit.
    assert np.all(jump <= 1e-9 * (1.0 + np.abs(commands[s]))), jump
    # A plain reset instead: the same check fails, by far (the test can tell the difference).
    commands, s = fly_with_switch(first, second, bumpless=False)
    jump, bound = jump_and_bound(commands, s)
    assert np.max(jump / bound) > 10.0, (jump, bound)


@pytest.mark.parametrize('name, config', [
    ('pid', {'kp_xy': 30.0, 'ki_rp': 5.0}),
    ('lqr', {'q_pos_xy': 40.0}),
    ('lqr', {'integral': False}),
    ('ladrc', {'omega_c_xy': 6.0, 'omega_o_rp': 80.0}),
    ('ladrc', FULL_ORDER_ESO),
    ('ladrc', {**FULL_ORDER_ESO, 'eso_discretisation': 'zoh'}),
    ('ladrc', {'nlsef_enabled': True}),
])
def test_changing_gains_in_flight_does_not_jump(name, config):
    commands, s = fly_with_switch(name, name, config=config)
    jump, bound = jump_and_bound(commands, s)
    if name == 'lqr' and config.get('integral') is False:
        # Without integral states LQR has nothing to absorb what its position law alone would
        # command differently, so the command jumps: a limitation of that configuration, shown
        # here so it cannot go unnoticed (the README says so too).
        assert np.any(jump > bound), (jump, bound)
        return
    assert np.all(jump <= bound), f'{name} {config}: jump {jump} > one step {bound}'


def test_initialize_with_unusable_inputs_is_a_plain_reset():
    controller = make_controller('pid', VEHICLE.nominal(), RATE)
    state = QuadState.at_rest((0.0, 0.0, 1.0))
    controller.initialize(0.0, state, REFERENCE(0.0), WrenchCommand(float('nan')))
    assert not np.any(controller.position_pid.integral)
    assert np.all(np.isfinite(controller.update(0.0, state, REFERENCE(0.0)).as_array()))
