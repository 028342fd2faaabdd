#!/usr/bin/env python3
"""Paper Table 4: spiral tracking under pulse torques, PID vs LQR vs LADRC (+ rotorpy SE3).

Protocol (paper Section 5.3): every controller flies the same 3-D spiral (3 turns, radius 5 m,
altitude 3 -> 10 m) on the same plant (quad_sim, RK4 at 1 kHz, rotor lag, true mass and
inertia scaled by the scenario's unknown uncertainty) with the same four pulse torques, at the
same control rate, starting in hover on the spiral's first point. Reported per controller:
mean absolute error per axis over the whole flight (Table 4) and inside the pulse windows,
RMSE and ITAE, and for each pulse the peak error norm, the recovery time and the mean error in
its window (quad_control.closed_loop.RecoveryBand: window = pulse start to end + 2 s; recovered
= back within 2x the 95th percentile of the error over the second before, at least 1 mm), each
with our control law (reference velocity and acceleration fed forward) and in the paper's eq. 38
form without feed-forward (``feedforward: false``, same gains). The paper's numbers are printed alongside; they
come from a different (unpublished) vehicle, spiral speed and pulse set, so only the ordering
and the rough size are comparable.

Two sensing conditions are flown with the same seed: "ideal" (exact odometry, the paper's
setting; the Table 4 comparison) and "noisy" (white odometry noise with rotorpy's default
motion-capture densities, quad_control.closed_loop.SensorNoise.from_density).
Two more LADRC rows: the paper's third-order LESO on the output alone (eqs. 34-35, its own
tuned gains, quad_control.ladrc.FULL_ORDER_ESO), and an ablation whose observers do not model
the nominal motor lag.

Outside baseline: rotorpy's SE3Control (Lee et al. geometric controller) with its own default
gains, fed our vehicle's nominal parameters; its cmd_thrust / cmd_moment are our
WrenchCommand's thrust / torque. Those gains were chosen for rotorpy's own vehicle: on ours
(30 ms motors, 0.23 N*m of yaw authority at hover) its yaw loop limit-cycles (+-0.15 rad/s),
the mixer saturates two thirds of the time and the lost thrust leaves it hovering 19 cm low
even on the nominal plant, which is most of its z error.

``--transients`` adds a table of 1 m steps from hover in 26 directions on four plants (lighter
to heavier than the nominal model): how often each controller crashes, tilts past 0.8 rad or
has not settled within 5 cm after 6 s.

Goals (printed with pass/fail, per sensing condition): LADRC's MAE at most half of the
paper's LADRC MAE on every axis, and below rotorpy SE3's MAE on every axis.

``--tune`` runs the gain search behind the defaults in quad_control's config dataclasses
(config/controllers.yaml, quad_control.ladrc.FULL_ORDER_ESO; ``--tuned-file`` records the result,
config/tuned_gains.yaml, which the defaults must equal), one protocol and one budget for every
controller: a multiplicative compass search from hand-set gains of comparable bandwidth
(TUNE_START) with the same acceptance rule, ``--budget`` evaluations per stage, each flying every
flight of the TRAINING set quad_control/config/tuning_flights.yaml (written down there: spirals
of other radii, heights and speeds, a figure-eight path, a hover, pulses on other axes and of
other sizes and times, plants lighter and heavier than the benchmark's with slower motors,
odometry noise of other seeds and a step of latency, and 1 m steps from hover). The benchmark
and the campaigns' test flights are never in it (a test checks it). The cost is the summed
per-axis MAE of the true position averaged over the tracking flights, plus CONSTRAINT_WEIGHT
times a penalty unless every step flight settles (error within ``settle`` over its whole last
second, no command swinging over a quarter of its range there) without crash or tilt beyond
the cascade's limit, and the first step flight of a stage, flown again with each documented
option the by-construction tests fly on the defaults (OPTION_STEPS: LADRC's tracking
differentiator, nonlinear error feedback, ...), ends within OPTION_SETTLE. Candidates that
ask more than the control rate gives (a channel pole beyond 0.5 / dt, a filter above Nyquist:
quad_control.tuning.sampling_violations) are rejected unflown. Two stages (tuning_stages): first with the first step only, then, from that result,
with all of them.

Every flight is a ``track`` trial of quad_campaign (the campaign engine): the benchmark rows and
the transient table run as campaigns on an embedded Ray instance (``--workers``, default all
cores), and the tuning search calls the same trial function in this process (each step of a
compass search depends on the last). The odometry noise of a trial is drawn from
``numpy.random.default_rng([seed, 1])``. The SE3 row's controller is ``bench_tracking:RotorpySE3``
(the engine loads controllers outside quad_control by ``module:Factory``).

Run (after ``scripts/setup.sh --bench`` and ``source scripts/env.sh``):
      python bench/bench_tracking.py            (under a minute)
      python bench/bench_tracking.py --tune --controllers pid     (10-30 CPU-minutes per controller)
      python bench/bench_tracking.py --tune --controllers ladrc --eso-order full
      python bench/bench_tracking.py --transients   (a few minutes more)
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from quad_bringup.paths import share_directory, tracking_scenario
from quad_campaign.engine import execute
from quad_campaign.spec import campaign_from_dict
from quad_campaign.trials import get_kind, noise_level
from quad_control.ladrc import ESO_ORDERS, ESO_POSITION_INPUTS, FULL_ORDER_ESO
from quad_control.registry import CONFIGS
from quad_control.scenario import load_scenario
from quad_sim.state import WrenchCommand
from quad_sim.vehicle import ROTOR_SPIN, rotor_positions

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
DEFAULT_SCENARIO = str(tracking_scenario("paper_spiral"))
# Ray workers import the SE3 adapter as bench_tracking:RotorpySE3 from this folder.
os.environ["PYTHONPATH"] = os.pathsep.join(
    [HERE] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])

#: Paper Table 4, MAE in m for x, y, z.
PAPER_MAE = {"pid": (0.1551, 0.1065, 0.0255), "lqr": (0.1126, 0.0830, 0.0210),
             "ladrc": (0.1035, 0.0789, 0.0143)}
LABELS = {"pid": "PID", "lqr": "LQR", "ladrc": "LADRC", "se3": "SE3 (rotorpy)"}


class RotorpySE3:
    """rotorpy.controllers.quadrotor_control.SE3Control behind our Controller interface."""

    name = "se3"

    def __init__(self, vehicle, rate_hz: float = 250.0) -> None:
        from rotorpy.controllers.quadrotor_control import SE3Control

        nominal = vehicle.nominal()
        pos = rotor_positions(nominal)
        ixx, iyy, izz = nominal.inertia
        params = {
            "mass": nominal.mass, "Ixx": ixx, "Iyy": iyy, "Izz": izz,
            "Ixy": 0.0, "Ixz": 0.0, "Iyz": 0.0,
            # rotorpy's parasitic drag is quadratic; SE3Control only stores these.
            "c_Dx": 0.0, "c_Dy": 0.0, "c_Dz": 0.0,
            "num_rotors": 4,
            "rotor_pos": {f"r{i + 1}": pos[i] for i in range(4)},
            "rotor_directions": np.array(ROTOR_SPIN),
            "rotor_speed_min": nominal.rotor_speed_min, "rotor_speed_max": nominal.rotor_speed_max,
            "k_eta": nominal.thrust_coefficient, "k_m": nominal.drag_coefficient,
            "k_d": 0.0, "k_z": 0.0, "k_flap": 0.0,
            "tau_m": nominal.motor_time_constant,
        }
        self._controller = SE3Control(params)
        self._controller.g = nominal.gravity
        self.rate_hz = rate_hz

    def reset(self) -> None:
        """SE3Control keeps no state."""

    def update(self, t, state, reference):
        flat = {"x": reference.position, "x_dot": reference.velocity,
                "x_ddot": reference.acceleration, "x_dddot": np.zeros(3),
                "x_ddddot": np.zeros(3), "yaw": reference.yaw, "yaw_dot": reference.yaw_rate}
        out = self._controller.update(t, {"x": state.position, "v": state.velocity,
                                          "q": state.quaternion, "w": state.angular_velocity},
                                      flat)
        return WrenchCommand(thrust=float(out["cmd_thrust"]), torque=out["cmd_moment"])


def trial_params(name, overrides=None):
    """``track`` trial parameters of controller ``name`` with config ``overrides``."""
    if name == "se3":
        return {"controller": "bench_tracking:RotorpySE3"}
    params = {"controller": name}
    params.update({f"gains.{k}": v for k, v in (overrides or {}).items()})
    return params


def run_campaign(spec, workers):
    """Rows (flat dicts, trial order) of a campaign mapping run on the engine."""
    camp = campaign_from_dict(spec, source="bench_tracking")
    return execute(camp, workers=workers, progress=sys.stderr.isatty(), figures=False).table.to_pylist()


# --- tuning -------------------------------------------------------------------------------
#: Gains searched per controller (same count of knobs within +-1, same budget of flights).
TUNE_KNOBS = {
    "pid": ("kp_xy", "ki_xy", "kd_xy", "kp_z", "ki_z", "kd_z", "kp_rp", "ki_rp", "kd_rp",
            "kp_yaw", "kd_yaw", "d_cutoff_pos_hz", "d_cutoff_att_hz"),
    "lqr": ("q_pos_xy", "q_vel_xy", "q_int_xy", "q_pos_z", "q_vel_z", "q_int_z", "q_att_rp",
            "q_rate_rp", "r_torque_rp", "q_att_yaw", "r_torque_yaw", "rate_cutoff_pos_hz",
            "rate_cutoff_att_hz"),
    "ladrc": ("omega_c_xy", "omega_o_xy", "omega_c_z", "omega_o_z", "omega_c_rp", "omega_o_rp",
              "omega_c_yaw", "omega_o_yaw", "b0_scale"),
}

#: Where the search starts: hand-set gains of comparable loop bandwidths (position loops
#: about 2-3 rad/s, attitude loops about 14 rad/s), the state before any tuning.
TUNE_START = {
    "pid": {"kp_xy": 4.0, "ki_xy": 1.0, "kd_xy": 3.6, "kp_z": 6.0, "ki_z": 3.0, "kd_z": 4.5,
            "kp_rp": 200.0, "ki_rp": 50.0, "kd_rp": 24.0, "kp_yaw": 40.0, "kd_yaw": 10.0,
            "d_cutoff_pos_hz": 30.0, "d_cutoff_att_hz": 60.0},
    # LQR's weights set its loops only jointly (the Riccati gains couple them): these are the
    # weights whose cascade realisation has PID's start gains, (kp, kd, ki) of every channel
    # fitted by least squares (quad_control.tuning.channel_gains; roll/pitch has no integral in
    # LQR's design, yaw within 12 %), so both searches start from the same loops. The
    # earlier start (q_att_rp 4, q_rate_rp 0.05) began with an attitude loop of 9.4 rad/s at
    # damping 0.71, and the search from it ended with a tilt overshoot it could not remove.
    "lqr": {"q_pos_xy": 62.6, "q_vel_xy": 37.0, "q_int_xy": 7.11, "q_pos_z": 1.01, "q_vel_z": 0.928,
            "q_int_z": 1.01, "q_att_rp": 120.0, "q_rate_rp": 3.01, "r_torque_rp": 50.0,
            "q_att_yaw": 84.9, "r_torque_yaw": 50.0, "rate_cutoff_pos_hz": 30.0,
            "rate_cutoff_att_hz": 60.0},
    # Every LADRC observer at 4 x its loop's bandwidth, inside the usual 3-5 x rule
    # (quad_control.tuning.MIN_OBSERVER_SEPARATION).
    "ladrc": {"omega_c_xy": 2.5, "omega_o_xy": 10.0, "omega_c_z": 3.0, "omega_o_z": 12.0,
              "omega_c_rp": 14.0, "omega_o_rp": 56.0, "omega_c_yaw": 6.0, "omega_o_yaw": 24.0,
              "b0_scale": 1.0},
}

#: A step must lower the tuning cost by this fraction to be kept, so no gain drifts to an
#: extreme for a negligible gain in the cost.
TUNE_MIN_IMPROVEMENT = 0.005

#: Evaluations per controller and stage (each evaluation flies every training flight of the
#: stage once): the same budget for every controller.
TUNE_BUDGET = 120

#: Control rate of every training flight (the tracking scenario's), Hz.
TUNE_RATE_HZ = 250.0

#: Cost of a crashed tracking flight (m), on top of its MAE.
CRASH_COST = 10.0

#: Penalty (m) per pulse of a tracking flight that has not brought the error back within twice
#: its pre-pulse band by the end of its window (pulse end + 2 s, cut at the next pulse:
#: quad_control.closed_loop.RecoveryBand's defaults, the track trial's pulse<i>_recovery NaN).
#: test_tracking_bounds.py asks the same of its pulse within 4 s; without this term the search
#: kept an LQR whose integral mode took 4.7 s there.
UNRECOVERED_PULSE = 0.01

#: Weight of the penalties (its violations in m, rad and fractions of a range): at the crash
#: cost's scale, so that 1 mm of unsettled error costs more than a 20 % better tracking MAE and
#: the search treats the by-construction checks as constraints rather than trading them away
#: (at weight 1 the earlier run kept a PID whose steps limit-cycled at 2.5 cm).
CONSTRAINT_WEIGHT = 10.0


#: A step flight has settled when, over its last SETTLE_WINDOW s, the error norm stays within
#: the training set's ``settle`` (m) - not only its last sample, which a limit cycle crosses
#: twice per period - and no command component (thrust, torque x, y, z) swings over more than
#: COMMAND_SWING of its range (the cascade's thrust range, 2 J0 times the angular-acceleration
#: limit): a relay-like oscillation can hold the position while riding a limit, as a yaw loop
#: with omega_o_yaw 36 rad/s did. The same check for every controller; test_hover.py asks the
#: same of its 1 m steps (settled within 5 cm over the last 2 s of 8).
SETTLE_WINDOW = 1.0
COMMAND_SWING = 0.25


def command_ranges(controller):
    """Span (4,) of each command component the cascade of ``controller`` can give: thrust N,
    torque x, y, z N*m."""
    cas = controller.cascade
    return np.concatenate([[cas.thrust_range[1] - cas.thrust_range[0]],
                           2.0 * cas.inertia * cas.alpha_limit])


#: Documented options each controller's by-construction tests fly a step with on the default
#: gains (test_ladrc.py's test_options_fly_a_step: the tracking differentiator, the nonlinear
#: error feedback, both, the ESO without the actuator lag, the ESO fed the set-point). Gains
#: that only work without them are not defaults, so the first step flight of every stage is also
#: flown with each of them. Options that select another variant (eso_order) are left out: that
#: variant has its own gains. PID and LQR have no such option (LQR's ``integral`` is part of its
#: design, off only in a unit test of the gain matrix).
OPTION_STEPS = {
    "pid": (),
    "lqr": (),
    "ladrc": ({"td_enabled": True}, {"nlsef_enabled": True},
              {"td_enabled": True, "nlsef_enabled": True}, {"eso_actuator_lag": False},
              {"eso_position_input": "setpoint"}),
}

#: An option's step flight passes when it does not crash and its error norm stays within
#: OPTION_SETTLE (m) over the last SETTLE_WINDOW s: the bound test_options_fly_a_step puts on
#: its final error. The options are alternatives the defaults are not tuned for, so the tilt,
#: the command swing and ``settle`` are not asked of them (the shipped defaults ride the tilt
#: limit with the TD).
OPTION_SETTLE = 0.1


def option_penalty(name, overrides, flight):
    """Summed violations (1 per crash, else m beyond OPTION_SETTLE) of ``flight`` flown with
    ``overrides`` and each of OPTION_STEPS[name]."""
    from quad_campaign.trials import fly_track

    penalty = 0.0
    for option in OPTION_STEPS[name]:
        flown = {**(overrides or {}), **option}
        m, log = fly_track({**flight.params, **trial_params(name, flown)}, flight.seed)
        if m["crashed"]:
            penalty += 1.0
            continue
        penalty += max(0.0, tail_error(log, log.t >= log.t[-1] - SETTLE_WINDOW) - OPTION_SETTLE)
    return penalty


def tail_error(log, last):
    """Largest error norm (m) of the flight ``log`` over the samples ``last``."""
    return float(np.linalg.norm(log.error[last], axis=1).max())


def step_penalty(training, name, overrides, steps):
    """0 when every step flight of ``steps`` is clean, else the summed size of the violations:
    a crash counts 1, else the tilt beyond the cascade's ``max_tilt`` (rad), plus the largest
    error norm over the last SETTLE_WINDOW s beyond ``training.settle`` (m), plus the largest
    command swing over that window beyond COMMAND_SWING of the component's range; plus the
    first step flown with each documented option (:func:`option_penalty`)."""
    from quad_campaign.trials import fly_track

    if not steps:
        return 0.0
    max_tilt = CONFIGS[name](**(overrides or {})).max_tilt
    penalty = option_penalty(name, overrides, steps[0])
    ranges = command_ranges(log_controller(name, overrides))   # the same for every flight
    for flight in steps:
        m, log = fly_track({**flight.params, **trial_params(name, overrides)}, flight.seed)
        if m["crashed"]:
            penalty += 1.0
            continue
        last = log.t >= log.t[-1] - SETTLE_WINDOW
        swing = float((np.ptp(log.command[last], axis=0) / ranges).max())
        penalty += (max(0.0, m["max_tilt"] - max_tilt) + max(0.0, tail_error(log, last) - training.settle)
                    + max(0.0, swing - COMMAND_SWING))
    return penalty


def log_controller(name, overrides):
    """A controller ``name`` with ``overrides`` on the nominal vehicle at the training set's
    250 Hz (what the limits and the sampling check read; the flights build their own)."""
    from quad_control.registry import make_controller
    from quad_sim.vehicle import load_vehicle

    return make_controller(name, load_vehicle(), TUNE_RATE_HZ, dict(overrides or {}))


def infeasible(name, overrides):
    """Why the gains ``overrides`` of ``name`` ask more than the control rate gives
    (quad_control.tuning.sampling_violations; empty: they do not). Such a candidate is rejected
    without flying: it costs no evaluation of the budget."""
    from quad_control.tuning import sampling_violations

    try:
        return sampling_violations(log_controller(name, overrides))
    except ValueError as exc:
        return [str(exc)]


def tuning_cost(training, name, overrides, steps):
    """Mean over the training set's tracking flights of the summed per-axis MAE of the *true*
    position (their odometry noise keeps gains from growing without bound), CRASH_COST per
    crash, plus CONSTRAINT_WEIGHT times the penalties: UNRECOVERED_PULSE for each pulse of a
    tracking flight not back in its band within its window, and the step-response penalty over
    ``steps`` (:func:`step_penalty`)."""
    track = get_kind("track")
    total, unrecovered = 0.0, 0
    for flight in training.tracking:
        try:
            m = track.run({**flight.params, **trial_params(name, overrides)}, flight.seed)
        except ValueError:
            return math.inf
        total += m["mae_x"] + m["mae_y"] + m["mae_z"] + (CRASH_COST if m["crashed"] else 0.0)
        unrecovered += m["pulses_unrecovered"]
    penalty = UNRECOVERED_PULSE * unrecovered + step_penalty(training, name, overrides, steps)
    return total / len(training.tracking) + CONSTRAINT_WEIGHT * penalty


def compass_search(name, training, budget, start=None, log_every=True, steps=None):
    """Multiplicative compass search over TUNE_KNOBS[name] from ``start`` (TUNE_START).

    Each knob in turn is multiplied by f and by 1/f; a step that lowers the cost by at least
    TUNE_MIN_IMPROVEMENT is kept at once. After a sweep without improvement f <- sqrt(f).
    Stops after ``budget`` evaluations (each flies every training flight once) or when
    f < 1.05. A step to gains beyond the control rate (:func:`infeasible`) is rejected unflown
    and not counted.
    """
    steps = training.steps if steps is None else steps
    x = dict(TUNE_START[name] if start is None else start)
    why = infeasible(name, x)
    if why:
        raise ValueError(f"{name}: the search cannot start from gains the control rate cannot "
                         f"realise: {'; '.join(why)}")
    best = tuning_cost(training, name, x, steps)
    evals, rejected = 1, 0
    factor = 1.6
    print(f"[{name}] start cost {best:.5f}", flush=True)
    while evals < budget and factor > 1.05:
        improved = False
        for k in TUNE_KNOBS[name]:
            for f in (factor, 1.0 / factor):
                if evals >= budget:
                    break
                trial = dict(x)
                trial[k] = x[k] * f
                if infeasible(name, trial):
                    rejected += 1
                    continue
                cost = tuning_cost(training, name, trial, steps)
                evals += 1
                if cost < best * (1.0 - TUNE_MIN_IMPROVEMENT):
                    best, x, improved = cost, trial, True
                    if log_every:
                        print(f"[{name}] eval {evals:3d} cost {best:.5f} {k}={trial[k]:.4g}", flush=True)
                    break
        if not improved:
            factor = math.sqrt(factor)
    if rejected:
        print(f"[{name}] {rejected} candidate(s) rejected unflown: beyond the control rate "
              "(quad_control.tuning.sampling_violations)", flush=True)
    return x, best, evals


def tuning_stages(training):
    """The search runs in two stages with the same budget each: stage 1 checks the first step
    flight only, stage 2 continues from its result with every step flight. Searched from the
    hand-set start against all the heavy-plant steps at once, PID and LQR stalled where each
    gain that improves the tracking costs a penalty in one of them."""
    return (training.steps[:1], training.steps)


def significant(value, digits=4):
    """``value`` rounded to ``digits`` significant digits, as a float (how defaults are written)."""
    return float(f"{value:.{digits}g}")


def tuned_variant(name, options):
    """Key of a tuning result: the controller name, then each fixed option's value
    (``ladrc_full`` for ``{"eso_order": "full"}``)."""
    return "_".join([name] + [str(v) for _, v in sorted((options or {}).items())])


def write_tuned(path, name, options, x, cost, evals, cpu, budget):
    """Merge one controller's result into the tuning-result YAML ``path`` (created if absent):
    ``<variant>: {options, gains (4 significant digits, the defaults' precision), cost,
    evaluations, cpu_min, budget}``. quad_control's test_tuned_defaults.py checks that the
    config defaults equal these gains."""
    import yaml

    path = Path(path)
    data = (yaml.safe_load(path.read_text(encoding="utf-8")) or {}) if path.exists() else {}
    data[tuned_variant(name, options)] = {
        "options": dict(options or {}),
        "gains": {k: significant(v) for k, v in x.items() if k in TUNE_KNOBS[name]},
        "cost": significant(cost), "evaluations": int(evals), "cpu_min": round(cpu / 60.0, 1),
        "budget": int(budget)}
    header = ("# Results of `python bench/bench_tracking.py --tune --tuned-file <this file>` "
              "(one entry per\n# controller variant). The config defaults equal these gains "
              "(test/test_tuned_defaults.py).\n")
    path.write_text(header + yaml.safe_dump(data, sort_keys=True), encoding="utf-8")


def run_tuning(names, budget, ladrc_options=None, training_file=None, tuned_file=None):
    """Two-stage compass search per controller on the training set (quad_control.tuning);
    ``ladrc_options`` (fixed, not searched) select the LADRC variant, e.g. {"eso_order": "full"}.
    Prints the gains and the CPU time each controller took; with ``tuned_file`` also merges
    them into that YAML (:func:`write_tuned`)."""
    from quad_control.tuning import load_training_set

    training = load_training_set(training_file)
    print(f"training set {training.source}: {len(training.tracking)} tracking flights "
          f"({', '.join(f.name for f in training.tracking)}), {len(training.steps)} step flights; "
          f"budget {budget} evaluations per stage", flush=True)
    results = {}
    for name in names:
        cpu0 = time.process_time()
        x = dict(TUNE_START[name])
        if name == "ladrc":
            x.update(ladrc_options or {})
        total = 0
        for stage, steps in enumerate(tuning_stages(training), start=1):
            print(f"[{name}] stage {stage}: {len(steps)} step flight(s)", flush=True)
            x, cost, evals = compass_search(name, training, budget, start=x, steps=steps)
            total += evals
            print(f"[{name}] stage {stage}: best tuning cost {cost:.5f} after {evals} evaluations",
                  flush=True)
        cpu = time.process_time() - cpu0
        results[name] = (x, cost, total, cpu)
        if tuned_file:
            options = {k: v for k, v in x.items() if k not in TUNE_KNOBS[name]}
            write_tuned(tuned_file, name, options, x, cost, total, cpu, budget)
        print(f"\n[{name}] gains (tuning cost {cost:.5f} m, {total} evaluations, "
              f"{cpu / 60.0:.1f} CPU-min):")
        for k, v in x.items():
            print(f"    {k}: {v}" if isinstance(v, str) else f"    {k}: {v:.4g}")
        print(flush=True)
    return results


# --- report -------------------------------------------------------------------------------
#: Rows of the report: label -> (controller name, config overrides).
ROWS = {
    "pid": ("pid", None),
    "lqr": ("lqr", None),
    "ladrc": ("ladrc", None),
    "se3": ("se3", None),
    # LADRC with the paper's third-order LESO on the output alone, with its own tuned gains.
    "ladrc_full": ("ladrc", FULL_ORDER_ESO),
    # Ablation: LADRC whose observers do not model the motor lag.
    "ladrc_nolag": ("ladrc", {"eso_actuator_lag": False}),
}
LABELS["ladrc_full"] = "LADRC full LESO"
LABELS["ladrc_nolag"] = "LADRC no-lag"
CONDITIONS = ("ideal", "noisy")
#: Control-law forms of every row: ours (reference velocity and acceleration fed forward) and
#: the paper's eq. 38 (the law sees the reference position only; ``feedforward: false``).
FORMS = ("ours", "paper form")
#: Seed of the benchmark's odometry noise (the tuning's training flights use 101-104).
BENCH_SEED = 0


def fmt(v, width=8, digits=4):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "n/a".rjust(width)
    return f"{v:{width}.{digits}f}"


def axes(r, metric="mae"):
    return [r[f"{metric}_{a}"] for a in "xyz"]


def pulse_table(scenario, results, condition, form):
    header = f"  {'controller':<15}"
    for p in scenario.pulses:
        named = "".join(a for a, tq in zip("xyz", p.torque) if tq != 0.0) or "f"
        header += f"{f't={p.start:g}s tau_{named}':>26}"
    print(header)
    for row, res in results.items():
        if (condition, form) not in res:
            continue
        r = res[(condition, form)]
        line = f"  {LABELS[row]:<15}"
        for i in range(1, len(scenario.pulses) + 1):
            peak, rec, mean = (r.get(f"pulse{i}_{m}") for m in ("peak", "recovery", "mean_error"))
            rec = "never" if rec is None or math.isnan(rec) else f"{rec:.2f}"
            line += (f"{peak:>9.4f} /{rec:>6} /{mean:>8.4f}" if peak is not None
                     else f"{'n/a':>9} /{'':>6} /{'':>8}")
        print(line)


def goals(results, condition):
    ok_all = True
    lad = results.get("ladrc", {}).get((condition, "ours"))
    if not lad:
        return ok_all
    lad_mae = axes(lad)
    for i, axis in enumerate("xyz"):
        goal = 0.5 * PAPER_MAE["ladrc"][i]
        ratio = lad_mae[i] / goal
        ok = ratio <= 1.0
        ok_all &= ok
        print(f"  [{condition}] LADRC MAE {axis} <= 0.5 x paper LADRC: {lad_mae[i]:.4f} vs {goal:.4f}  "
              f"ratio {ratio:5.2f}  {'PASS' if ok else 'FAIL'}")
    if "se3" in results:
        for i, axis in enumerate("xyz"):
            se3 = axes(results["se3"][(condition, "ours")])[i]
            ratio = lad_mae[i] / se3
            ok = ratio < 1.0
            ok_all &= ok
            print(f"  [{condition}] LADRC MAE {axis} <  SE3 (rotorpy) MAE:    {lad_mae[i]:.4f} vs {se3:.4f}  "
                  f"ratio {ratio:5.2f}  {'PASS' if ok else 'FAIL'}")
    return ok_all


def scenario_label(source: str) -> str:
    """The scenario file as a reader finds it: share/quad_bringup/... for a shipped one."""
    if not source:
        return ''
    share = share_directory()
    if Path(source).is_relative_to(share):
        return f"share/quad_bringup/{Path(source).relative_to(share)}"
    return os.path.relpath(source, ROOT)


def mae_table(results, form, metric, title):
    """One Table-4 block: ``metric`` per axis, ideal | noisy (| paper for the whole flight)."""
    paper = metric == "mae" and form == "ours"
    print(title)
    print(f"{'controller':<15}|{'ideal x':>8}{'y':>8}{'z':>8} |{'noisy x':>8}{'y':>8}{'z':>8} |"
          + (f"{'paper x':>8}{'y':>8}{'z':>8} |" if paper else "")
          + " crashed | wall s")
    for row, res in results.items():
        if ("ideal", form) not in res:
            continue
        mi, mn = res[("ideal", form)], res[("noisy", form)]
        pp = ""
        if paper:
            pp = ("".join(fmt(v) for v in PAPER_MAE[row]) if row in PAPER_MAE else " " * 24) + " |"
        crashed = ",".join(c for c in CONDITIONS if res[(c, form)]["crashed"]) or "no"
        wall = mi["wall_time"] + mn["wall_time"]
        print(f"{LABELS[row]:<15}|{''.join(fmt(v) for v in axes(mi, metric))} |"
              f"{''.join(fmt(v) for v in axes(mn, metric))} |{pp} {crashed:>7} | {wall:6.1f}")
    print()


def reduction_table(results, form):
    lad = results.get("ladrc", {})
    if ("ideal", form) not in lad:
        return
    print(f"MAE reduction of LADRC (x, y, z), {form}:  ideal | noisy" + (" | paper" if form == "ours" else "")
          + "   (negative: LADRC behind)")
    for other in ("pid", "lqr", "se3"):
        if ("ideal", form) not in results.get(other, {}):
            continue
        line = f"  vs {LABELS[other]:<13}"
        for c in CONDITIONS:
            line += "".join(f"{100.0 * (1.0 - axes(lad[(c, form)])[i] / axes(results[other][(c, form)])[i]):7.1f}%"
                            for i in range(3)) + " |"
        if other in PAPER_MAE and form == "ours":
            line += "".join(f"{100.0 * (1.0 - PAPER_MAE['ladrc'][i] / PAPER_MAE[other][i]):7.1f}%"
                            for i in range(3))
        print(line)
    print()


def report(scenario, results, noise):
    sp = scenario.spiral
    v = scenario.vehicle
    print(f"Scenario {scenario_label(scenario.source)}: spiral "
          f"{sp.turns:g} turns, R {sp.radius:g} m, z {sp.z_start:g}->{sp.z_end:g} m, {sp.duration:g} s; "
          f"{len(scenario.pulses)} torque pulses; true mass x{v.mass_scale:g}, inertia "
          f"x{v.inertia_scale:g} (unknown to the controllers); control {scenario.control_rate_hz:g} Hz; "
          f"plant RK4 1 kHz with rotor lag")
    print("ideal = exact odometry (the paper's setting); noisy = odometry with white noise of "
          f"rotorpy's mocap densities (sigma {noise.position * 1000:.1f} mm, "
          f"{noise.velocity * 100:.1f} cm/s, {math.degrees(noise.attitude):.2f} deg, "
          f"{noise.angular_velocity:.4f} rad/s), seed {BENCH_SEED}")
    print("ours = reference velocity and acceleration fed forward; paper form = eq. 38, the law sees "
          "the reference position only (feedforward: false), same gains")
    print("pulse window = pulse start to its end + 2 s (cut at the next pulse); band = 95th "
          "percentile of the error norm over the second before (>= 1 mm); recovered = back within "
          "2x the band for good")
    print()
    for form in FORMS:
        mae_table(results, form, "mae", f"Table 4, {form}: MAE per axis (m), whole flight")
        mae_table(results, form, "pulse_mae", f"Table 4, {form}: MAE per axis (m) inside the pulse windows")
        reduction_table(results, form)
    mae_table(results, "ours", "rmse", "RMSE per axis (m), ours")
    mae_table(results, "ours", "itae", "ITAE per axis (m*s^2), ours")
    for form in FORMS:
        for c in CONDITIONS:
            print(f"Per pulse [{c}, {form}]: peak error norm (m) / recovery time (s) / mean error norm "
                  "in the window (m)")
            pulse_table(scenario, results, c, form)
            print()
    print("Goals (ours)")
    ok = {c: goals(results, c) for c in CONDITIONS}
    print("  all goals: " + ", ".join(f"{c} {'PASS' if ok[c] else 'FAIL'}" for c in CONDITIONS))
    return ok


# --- large transients --------------------------------------------------------------------
#: Plants of the transient table: (mass scale, inertia scale), lighter to heavier than the
#: nominal model, the benchmark's plant (1.1 / 1.15) among them.
TRANSIENT_PLANTS = ((0.9, 0.85), (1.0, 1.0), (1.1, 1.15), (1.2, 1.25))
TRANSIENT_DURATION = 6.0   # s
TRANSIENT_SETTLED = 0.05   # m, error norm at the end
TRANSIENT_TILT = 0.8       # rad, largest roll or pitch allowed on the way (test_hover's bound)
TRANSIENT_TARGET = (0.0, 0.0, 3.0)   # m, set-point of every step from hover


def transient_offsets():
    """26 unit offsets: 8 headings x elevations -45, 0, +45 deg, plus straight up and down."""
    out = []
    for az in range(0, 360, 45):
        for el in (-45, 0, 45):
            a, e = math.radians(az), math.radians(el)
            out.append((math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)))
    return out + [(0.0, 0.0, 1.0), (0.0, 0.0, -1.0)]


def transient_table(scenario_file, names, workers):
    """Failures of 1 m steps from hover (every transient_offsets() on every TRANSIENT_PLANTS)."""
    offsets = transient_offsets()
    print(f"Large transients: 1 m steps from hover in {len(offsets)} directions on "
          f"{len(TRANSIENT_PLANTS)} plants (mass x, inertia x), {TRANSIENT_DURATION:g} s each; a "
          f"failure is a crash, a tilt above {TRANSIENT_TILT:g} rad or an error above "
          f"{TRANSIENT_SETTLED * 100:g} cm at the end")
    base = {"scenario": scenario_file, "reference": "step", "step.final": list(TRANSIENT_TARGET),
            "step.time": 0.0, "duration": TRANSIENT_DURATION, "pulses": "none"}
    rows = run_campaign({
        "kind": "track", "settings": base,
        "factors": {
            "row": {"cases": {row: trial_params(*ROWS[row]) for row in names}},
            "plant": {"zip": {"vehicle.mass_scale": [m for m, _ in TRANSIENT_PLANTS],
                              "vehicle.inertia_scale": [j for _, j in TRANSIENT_PLANTS]},
                      "labels": [f"{m:g} / {j:g}" for m, j in TRANSIENT_PLANTS]},
            "offset": {"zip": {"step.initial": [list(np.array(TRANSIENT_TARGET) + np.array(o)) for o in offsets]},
                       "labels": [f"{i}" for i in range(len(offsets))]},
        }}, workers)
    header = f"{'controller':<15}|" + "".join(f"{f'{m:g} / {j:g}':>12}" for m, j in TRANSIENT_PLANTS)
    print(header + f" | {'failures':>8} | worst tilt rad | wall s")
    for row in names:
        mine = [r for r in rows if r["row"] == row]
        fails = []
        for m, j in TRANSIENT_PLANTS:
            label = f"{m:g} / {j:g}"
            fails.append(sum(bool(r["crashed"] or r["max_tilt"] > TRANSIENT_TILT
                                  or r["final_error"] > TRANSIENT_SETTLED)
                             for r in mine if r["plant"] == label))
        worst = max(r["max_tilt"] for r in mine)
        wall = sum(r["wall_time"] for r in mine)
        total = len(offsets) * len(TRANSIENT_PLANTS)
        print(f"{LABELS[row]:<15}|" + "".join(f"{f'{n}/{len(offsets)}':>12}" for n in fails)
              + f" | {f'{sum(fails)}/{total}':>8} | {worst:14.3f} | {wall:6.1f}", flush=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog="See the module docstring for the protocol.")
    parser.add_argument("--scenario", default=DEFAULT_SCENARIO, help="scenario YAML (default: %(default)s)")
    parser.add_argument("--controllers", default=",".join(ROWS),
                        help=f"comma-separated subset of {','.join(ROWS)} (default: all)")
    parser.add_argument("--duration", type=float, default=None,
                        help="override the spiral duration, s (default: the scenario's)")
    parser.add_argument("--workers", type=int, default=None,
                        help="parallel flights (the engine's embedded Ray CPUs; default: all cores)")
    parser.add_argument("--tune", action="store_true", help="rerun the gain search instead of the benchmark")
    parser.add_argument("--transients", action="store_true",
                        help="also fly 1 m steps from hover in 26 directions on 4 plants "
                             "(a few minutes)")
    parser.add_argument("--budget", type=int, default=TUNE_BUDGET,
                        help="tuning: evaluations per controller and stage, each flying every training flight "
                             "(default: %(default)s)")
    parser.add_argument("--training-set", default=None,
                        help="tuning: training-set YAML (default: quad_control's config/tuning_flights.yaml)")
    parser.add_argument("--tuned-file", default=None,
                        help="tuning: also merge the result into this YAML (the shipped one is "
                             "quad_control's config/tuned_gains.yaml, which the defaults must equal)")
    parser.add_argument("--eso-order", choices=ESO_ORDERS, default=None,
                        help="tuning: LADRC's observer order (default: LADRCConfig's)")
    parser.add_argument("--eso-position-input", choices=ESO_POSITION_INPUTS, default=None,
                        help="tuning: LADRC's position-observer input (default: LADRCConfig's)")
    args = parser.parse_args(argv)
    names = [n.strip() for n in args.controllers.split(",") if n.strip()]
    bad = [n for n in names if n not in ROWS]
    if bad:
        parser.error(f"unknown controller(s) {bad}; valid: {list(ROWS)}")
    scenario_file = os.path.abspath(args.scenario)
    scenario = load_scenario(scenario_file)
    if args.tune:
        options = {k: v for k, v in (("eso_order", args.eso_order),
                                     ("eso_position_input", args.eso_position_input)) if v is not None}
        tuned = [n for n in names if n in TUNE_KNOBS]
        if not tuned:
            parser.error(f"--tune: name at least one of {', '.join(TUNE_KNOBS)} in --controllers")
        if args.budget < 1:
            parser.error("--budget: must be >= 1")
        run_tuning(tuned, args.budget, options, args.training_set, args.tuned_file)
        return 0
    # Pulses stay at the scenario's times when --duration changes the spiral.
    settings = {"scenario": scenario_file, "pulse_timing": "absolute"}
    if args.duration is not None:
        settings["spiral.duration"] = args.duration
        scenario = type(scenario)(vehicle=scenario.vehicle,
                                  spiral=scenario.reference(duration=args.duration).config,
                                  control_rate_hz=scenario.control_rate_hz,
                                  schedule=scenario.schedule, source=scenario.source)
    noise = noise_level("mocap", scenario.control_rate_hz)
    if "se3" in names:
        try:
            import rotorpy.controllers.quadrotor_control  # noqa: F401
        except ImportError:
            print("rotorpy not installed (pip install -r requirements-bench.txt): SE3 row skipped")
            names.remove("se3")
    cases = {}
    for row in names:
        cases[row] = trial_params(*ROWS[row])
        if row != "se3":   # rotorpy's SE3 has no such switch
            cases[f"{row}|paper form"] = {**cases[row], "gains.feedforward": False}
    rows = run_campaign({
        "kind": "track", "settings": settings,
        "factors": {"row": {"cases": cases}, "noise": ["none", "mocap"]},
        "seeds": {"count": 1, "base": BENCH_SEED}}, args.workers)
    results = {row: {} for row in names}
    for r in rows:
        row, _, form = r["row"].partition("|")
        results[row][(CONDITIONS[("none", "mocap").index(r["noise"])], form or "ours")] = r
    report(scenario, results, noise)
    if args.transients:
        print()
        transient_table(scenario_file, names, args.workers)
    return 0


if __name__ == "__main__":
    sys.exit(main())
