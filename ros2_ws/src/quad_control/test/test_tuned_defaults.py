"""The gain defaults are the tuning's result, and the tuning keeps every gain inside what the
control rate can realise.

config/tuned_gains.yaml is written by ``python bench/bench_tracking.py --tune --tuned-file ...``
(one entry per controller variant). The config dataclasses' defaults and
``ladrc.FULL_ORDER_ESO`` must equal its gains: a rerun of the tuning that finds other gains, or
a hand edit of a default, fails here until the two agree again. The 10-minute search itself is
not rerun by any test (tests/test_tune_controllers.py flies a tiny one).
"""
import math

import numpy as np
import pytest
import yaml

from quad_control.ladrc import FULL_ORDER_ESO
from quad_control.registry import CONFIGS, make_controller
from quad_control.tuning import (MAX_POLE_DT, MIN_CASCADE_SEPARATION, MIN_OBSERVER_SEPARATION,
                                 channel_gains,
                                 filter_cutoffs, loop_rates, sampling_violations)
from quad_sim.paths import package_config_path
from quad_sim.vehicle import load_vehicle

import quad_control

RATE = 250.0
#: LADRC gains clear of every check (bench_tracking's TUNE_START), so each test below names
#: only the violation it makes.
LADRC_CLEAR = {"omega_c_xy": 2.5, "omega_o_xy": 10.0, "omega_c_z": 3.0, "omega_o_z": 12.0,
               "omega_c_rp": 14.0, "omega_o_rp": 56.0, "omega_c_yaw": 6.0, "omega_o_yaw": 24.0}
VARIANTS = {"pid": ("pid", {}), "lqr": ("lqr", {}), "ladrc": ("ladrc", {}),
            "ladrc_full": ("ladrc", {"eso_order": "full"})}


@pytest.fixture(scope="module")
def tuned():
    import os
    path = package_config_path(os.path.dirname(os.path.realpath(quad_control.__file__)),
                               "tuned_gains.yaml")
    with open(path, encoding="utf-8") as fh:
        return yaml.safe_load(fh)


def defaults_of(variant):
    name, options = VARIANTS[variant]
    if variant == "ladrc_full":
        return dict(FULL_ORDER_ESO)
    config = CONFIGS[name]()
    return {f: getattr(config, f) for f in config.__dataclass_fields__}


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_defaults_equal_the_tuning_result(tuned, variant):
    entry = tuned[variant]
    assert entry["options"] == VARIANTS[variant][1]
    defaults = defaults_of(variant)
    for knob, value in entry["gains"].items():
        assert defaults[knob] == value, f"{variant}.{knob}: default {defaults[knob]} != tuned {value}"
    for option, value in entry["options"].items():
        assert defaults[option] == value


def test_every_controller_had_the_same_budget(tuned):
    budgets = {v: tuned[v]["budget"] for v in VARIANTS}
    assert len(set(budgets.values())) == 1, budgets
    for v in VARIANTS:
        assert 1 <= tuned[v]["evaluations"] <= 2 * tuned[v]["budget"]   # two stages
        assert math.isfinite(tuned[v]["cost"])


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_the_defaults_respect_the_control_rate(variant):
    name, _ = VARIANTS[variant]
    config = FULL_ORDER_ESO if variant == "ladrc_full" else None
    controller = make_controller(name, load_vehicle(), RATE, config)
    assert sampling_violations(controller) == []


def test_pid_channel_poles_are_the_roots_of_its_polynomial():
    controller = make_controller("pid", load_vehicle(), RATE,
                                 {"kp_xy": 9.0, "kd_xy": 6.0, "ki_xy": 0.0})
    # s^3 + 6 s^2 + 9 s = s (s + 3)^2: the largest pole magnitude is 3 rad/s.
    assert loop_rates(controller)["xy"] == pytest.approx(3.0, rel=1e-6)
    assert channel_gains(controller)["xy"] == (9.0, 6.0, 0.0)


def test_lqr_channels_come_from_its_cascade_realisation():
    controller = make_controller("lqr", load_vehicle(), RATE)
    kp, kd, ki = channel_gains(controller)["z"]
    np.testing.assert_allclose((kp, kd, ki), controller.position_gains[2])
    poles = np.roots([1.0, kd, kp, ki])
    assert np.all(poles.real < 0.0)


def test_gains_beyond_the_rate_are_named():
    vehicle = load_vehicle()
    # The search without the bound went to omega_o_rp 671 rad/s (2.7 / dt) and a 153.6 Hz
    # gyro filter at 250 Hz (Nyquist 125 Hz).
    apart = LADRC_CLEAR
    fast_observer = make_controller("ladrc", vehicle, RATE, {**apart, "omega_o_rp": 671.1})
    (message,) = sampling_violations(fast_observer)
    assert "observer_rp" in message and "2.68" in message
    no_filter = make_controller("pid", vehicle, RATE, {"kp_xy": 4.0, "kd_xy": 3.6, "ki_xy": 1.0,
                                                       "d_cutoff_att_hz": 153.6})
    (message,) = sampling_violations(no_filter)
    assert "d_cutoff_att_hz" in message and "Nyquist" in message
    # The bound scales with the rate: at 1 kHz the same observer is within it.
    assert sampling_violations(make_controller("ladrc", vehicle, 1000.0,
                                               {**apart, "omega_o_rp": 400.0})) == []
    assert 400.0 / 1000.0 <= MAX_POLE_DT < 671.1 / RATE
    # A filter switched off (<= 0) is no filter to check.
    off = make_controller("lqr", vehicle, RATE, {"rate_cutoff_pos_hz": 0.0})
    assert "rate_cutoff_pos_hz" not in filter_cutoffs(off)


def test_an_attitude_loop_too_close_to_the_position_loop_is_named():
    vehicle = load_vehicle()
    # LADRC: the position loop's double pole at -omega_c_xy, the attitude loop's at -omega_c_rp.
    close = make_controller("ladrc", vehicle, RATE, {**LADRC_CLEAR, "omega_c_xy": 6.4,
                                                     "omega_o_xy": 26.0, "omega_c_rp": 14.85})
    (message,) = sampling_violations(close)
    assert message.startswith("cascade:") and "6.4" in message
    apart = make_controller("ladrc", vehicle, RATE,
                            {**LADRC_CLEAR, "omega_c_xy": 0.99 * 14.85 / MIN_CASCADE_SEPARATION,
                             "omega_o_xy": 20.0, "omega_c_rp": 14.85})
    assert sampling_violations(apart) == []
    # PID: the unconstrained search's position loop (13.5 rad/s) against its attitude loop (16.5).
    pid = make_controller("pid", vehicle, RATE, {"kp_xy": 16.38, "kd_xy": 14.75, "ki_xy": 0.3906,
                                                 "kp_rp": 125.0, "kd_rp": 24.0, "ki_rp": 19.53})
    assert [m for m in sampling_violations(pid) if m.startswith("cascade:")]


def test_an_observer_too_close_to_its_loop_is_named():
    vehicle = load_vehicle()
    apart = LADRC_CLEAR
    assert sampling_violations(make_controller("ladrc", vehicle, RATE, apart)) == []
    # The yaw observer of the search without this bound: 12.5 rad/s against a 12.1 rad/s loop.
    close = make_controller("ladrc", vehicle, RATE, {**apart, "omega_c_yaw": 12.14, "omega_o_yaw": 12.5})
    (message,) = sampling_violations(close)
    assert message.startswith("observer_yaw:") and "12.14" in message
    assert 12.5 < MIN_OBSERVER_SEPARATION * 12.14
