"""The trial kinds' parameters do what they say (fast flights and plans, no Ray)."""
import io
import math

import numpy as np
import pytest

from quad_campaign.engine import Progress
from quad_campaign.trials import ParamError, code_version, get_kind, noise_level

TRACK = get_kind("track")
PLAN = get_kind("plan")
SHORT = {"spiral.duration": 4.0, "spiral.ramp_time": 1.0, "spiral.turns": 0.5, "pulses": "none"}


def test_step_flights_start_at_the_initial_set_point():
    m = TRACK.run({"controller": "pid", "reference": "step", "step.initial": [0.0, 0.0, 3.0],
                   "step.final": [1.0, 0.0, 3.0], "step.time": 0.0, "duration": 5.0,
                   "pulses": "none"}, 0)
    assert not m["crashed"]
    assert m["max_x"] == pytest.approx(1.0, abs=1e-9)     # a 1 m error at the first sample
    assert m["final_error"] < 0.02 and 0.0 < m["max_tilt"] < 0.8


def test_pulse_scale_and_timing():
    base = {"controller": "ladrc", "spiral.duration": 20.0, "spiral.ramp_time": 3.0,
            "spiral.turns": 1.5}
    none = TRACK.run({**base, "pulses": "none"}, 0)
    weak = TRACK.run({**base, "pulse_scale": 0.5}, 0)
    strong = TRACK.run({**base, "pulse_scale": 1.5}, 0)
    assert "pulse1_peak" not in none
    assert weak["pulse_peak_max"] < strong["pulse_peak_max"]
    # Scaled timing: the scenario's 8/16/24/32 s of 40 s become 4/8/12/16 s of 20 s, so all four
    # pulses fall inside the flight; absolute timing leaves only the first two inside it.
    assert all(f"pulse{i}_peak" in weak for i in range(1, 5))
    absolute = TRACK.run({**base, "pulse_timing": "absolute"}, 0)
    assert math.isnan(absolute["pulse3_peak"]) and math.isnan(absolute["pulse4_peak"])


def test_motor_lag_mismatch_changes_the_flight_not_the_controller_model():
    a = TRACK.run({"controller": "ladrc", **SHORT}, 0)
    b = TRACK.run({"controller": "ladrc", **SHORT, "vehicle.motor_time_constant_scale": 1.5}, 0)
    assert a["mae_x"] != b["mae_x"]


def test_gains_preset_and_overrides():
    from quad_control.ladrc import FULL_ORDER_ESO

    full = TRACK.run({"controller": "ladrc", **SHORT, "gains_preset": "full_order_eso"}, 0)
    same = TRACK.run({"controller": "ladrc", **SHORT, **{f"gains.{k}": v for k, v in FULL_ORDER_ESO.items()}}, 0)
    assert full == same
    with pytest.raises(ParamError, match="gains_preset"):
        TRACK.validate({"controller": "pid", "gains_preset": "full_order_eso"})


def test_noise_levels_and_seeds():
    from quad_control.closed_loop import SensorNoise

    assert noise_level("mocap", 250.0) == SensorNoise.from_density(250.0)
    assert noise_level("none", 250.0) == SensorNoise()
    gps = noise_level("gps_imu", 250.0)
    assert gps.position == 0.02 and gps.velocity == 0.05
    assert not TRACK.stochastic({"noise": "none"})
    assert TRACK.stochastic({"noise": "mocap"}) and TRACK.stochastic({"pulse_jitter": 0.5})
    a = TRACK.run({"controller": "pid", **SHORT, "noise": "gps_imu"}, 0)
    b = TRACK.run({"controller": "pid", **SHORT, "noise": "gps_imu", "noise.position": 0.0}, 0)
    assert a["mae_x"] > b["mae_x"]


def test_path_references_from_waypoints_and_from_a_nested_plan():
    wp = TRACK.run({"controller": "lqr", "reference": "path", "pulses": "none",
                    "path.waypoints": [[0, 0, 3], [3, 0, 3], [3, 3, 4]], "path.max_speed": 1.5}, 0)
    assert wp["path_length"] > 6.0 and not wp["crashed"]
    plan = {"map": "small", "algorithm": "pso", "max_iterations": 5, "population_size": 20}
    planned = TRACK.run({"controller": "ladrc", "reference": "path", "pulses": "none",
                         "path.plan": plan, "path.max_speed": 8.0, "path.max_acceleration": 4.0}, 1)
    assert planned["path_length"] == pytest.approx(PLAN.run(plan, 1)["length"], rel=0.05)
    with pytest.raises(ParamError, match="path.plan.algorithm"):
        TRACK.validate({"reference": "path", "path.plan": {"algorithm": "nope"}})


def test_an_outside_controller_by_module_and_factory():
    # quad_control's PID class itself, loaded the way an outside controller would be.
    m = TRACK.run({"controller": "quad_control.pid:PIDController", **SHORT}, 0)
    assert m == TRACK.run({"controller": "pid", **SHORT}, 0)
    with pytest.raises(ParamError, match="cannot load"):
        TRACK.validate({"controller": "no.such.module:Thing"})


def test_plan_budget_and_inertia_prior():
    m = PLAN.run({"map": "small", "algorithm": "ga", "max_iterations": 3, "population_size": 12}, 0)
    assert m["nit"] >= 3 and len(m["convergence"]) >= 3
    PLAN.validate({"w_min": 0.5, "w_max": 0.95, "scale_inertia_prior": True})
    with pytest.raises(ParamError) as err:
        PLAN.validate({"w_min": 0.5, "w_max": 0.95})        # the default prior leaves the range
    assert err.value.key == "parameter_prior_end" or err.value.key.startswith("parameter_prior")
    with pytest.raises(ParamError, match="only for hamt_aisl_pso"):
        PLAN.validate({"algorithm": "pso", "scale_inertia_prior": True})


def test_code_versions_are_stable_hashes():
    for kind in ("plan", "track"):
        v = code_version(kind)
        assert len(v) == 16 and int(v, 16) >= 0 and code_version(kind) == v
    assert code_version("plan") != code_version("track")


def test_progress_prints_about_ten_lines_when_not_a_terminal():
    out = io.StringIO()
    bar = Progress(50, stream=out)
    for done in range(1, 51):
        bar.update(done, failed=done // 25)
    lines = out.getvalue().splitlines()
    assert len(lines) == 10
    assert "50/50 done, 2 failed" in lines[-1] and "ETA" in lines[-1]
    np.testing.assert_array_less(0, [len(x) for x in lines])


def test_mission_parameters_are_checked_without_starting_anything():
    mission = get_kind("mission")
    assert mission.num_cpus == 2.0
    mission.validate({"scenario": "smoke", "controller": "pid", "duration": 2.0})
    for bad, key in (({"scenario": "no_such_scenario"}, "scenario"), ({"controller": "mpc"}, "controller"),
                     ({"duration": -1.0}, "duration"), ({"keep_mcap": True}, "mcap_dir"),
                     ({"gains.kp_xy": 1.0}, "gains.kp_xy")):
        with pytest.raises(ParamError) as err:
            mission.validate(bad)
        assert err.value.key == key
    assert not mission.stochastic({"scenario": "smoke"})
    assert mission.stochastic({"scenario": "planned_mission"})


def test_every_kind_warms_up_once_per_process_and_a_failed_warm_up_is_left_to_the_trial():
    from quad_campaign import engine
    from quad_campaign.trials import KINDS

    for kind in KINDS.values():
        kind.warm_up()                   # the plan and track cores fly once, a mission does nothing
    engine._WARM.clear()
    engine._warm("plan")
    engine._warm("no_such_kind")         # get_kind raises: swallowed, the trial reports it
    assert engine._WARM == {"plan", "no_such_kind"}
