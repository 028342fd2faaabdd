#!/usr/bin/env python3
"""Paper Table 4: spiral tracking under pulse torques, PID vs LQR vs LADRC (+ rotorpy SE3).

Protocol (paper Section 5.3): every controller flies the same 3-D spiral (3 turns, radius 5 m,
altitude 3 -> 10 m) on the same plant (quad_sim, RK4 at 1 kHz, rotor lag, true mass and
inertia scaled by the scenario's unknown uncertainty) with the same four pulse torques, at the
same control rate, starting in hover on the spiral's first point. Reported per controller:
mean absolute error per axis over the whole flight (Table 4), maximum error per axis, and for
each pulse the maximum error norm and the recovery time (quad_control.closed_loop.RecoveryBand:
back within the pre-pulse mean error + 2 cm). The paper's numbers are printed alongside; they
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

``--tune`` reruns the gain search that produced the defaults in quad_control's config
dataclasses (and config/controllers.yaml): the same compass search from hand-set gains of
comparable bandwidth (TUNE_START), with the same budget of flights and the same acceptance
rule for every controller, on a *tuning* scenario that differs from the benchmark (nominal
and lighter plants instead of the benchmark's heavier one, other pulse times, signs and axes,
1.5 turns of the spiral in 20 s), so the benchmark itself is never tuned on. The tuning
flights have odometry noise (other seeds): without it every gain grows towards the stability
limit of the noise-free model and the pulses stop mattering. The cost is the summed per-axis
MAE of the true position, averaged over the two tuning flights, plus a penalty unless 1 m steps
from hover settle without crash or tilt beyond the cascade's limit. The search runs in two
stages (TUNING_STAGES): first with one horizontal step on the nominal plant, then, from that
result, with all four STEP_CASES (climbs and a descent on a plant heavier than the
benchmark's too).

Every flight is a ``track`` trial of quad_campaign (the campaign engine): the benchmark rows and
the transient table run as campaigns on an embedded Ray instance (``--workers``, default all
cores), and the tuning search calls the same trial function in this process (each step of a
compass search depends on the last). The odometry noise of a trial is drawn from
``numpy.random.default_rng([seed, 1])``. The SE3 row's controller is ``bench_tracking:RotorpySE3``
(the engine loads controllers outside quad_control by ``module:Factory``).

Run (after ``scripts/setup.sh --bench`` and ``source scripts/env.sh``):
      python bench/bench_tracking.py            (under a minute)
      python bench/bench_tracking.py --tune     (about 5-20 CPU-minutes per controller)
      python bench/bench_tracking.py --transients   (a few minutes more)
"""
from __future__ import annotations

import argparse
import math
import os
import sys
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
    "lqr": {"q_pos_xy": 20.0, "q_vel_xy": 4.0, "q_int_xy": 4.0, "q_pos_z": 40.0, "q_vel_z": 4.0,
            "q_int_z": 10.0, "q_att_rp": 4.0, "q_rate_rp": 0.05, "r_torque_rp": 50.0,
            "q_att_yaw": 4.0, "r_torque_yaw": 50.0, "rate_cutoff_pos_hz": 30.0,
            "rate_cutoff_att_hz": 60.0},
    "ladrc": {"omega_c_xy": 2.5, "omega_o_xy": 10.0, "omega_c_z": 3.0, "omega_o_z": 12.0,
              "omega_c_rp": 14.0, "omega_o_rp": 40.0, "omega_c_yaw": 6.0, "omega_o_yaw": 20.0,
              "b0_scale": 1.0},
}

#: A step must lower the tuning cost by this fraction to be kept, so no gain drifts to an
#: extreme for a negligible gain in the cost.
TUNE_MIN_IMPROVEMENT = 0.005

TUNING_PULSES = {"pulses": [
    {"start": 4.0, "duration": 0.3, "torque": [-0.9, 0.0, 0.0]},
    {"start": 8.0, "duration": 0.3, "torque": [0.0, 0.9, 0.0]},
    {"start": 12.0, "duration": 0.5, "torque": [0.0, 0.0, -0.12]},
    {"start": 16.0, "duration": 0.3, "torque": [0.65, 0.65, 0.0]},
]}


def tuning_flights(scenario_file):
    """Parameters of the two tuning flights: nominal, and 10 % lighter / 15 % less inertia (the
    benchmark's plant is heavier), other pulses, and 1.5 spiral turns in 20 s (about the
    benchmark's speed), with odometry noise."""
    out = []
    for mass_scale, inertia_scale in ((1.0, 1.0), (0.9, 0.85)):
        out.append({"scenario": scenario_file, "vehicle.mass_scale": mass_scale,
                    "vehicle.inertia_scale": inertia_scale, "spiral.turns": 1.5,
                    "spiral.z_end": 6.5, "spiral.duration": 20.0, "spiral.ramp_time": 3.0,
                    "pulses": TUNING_PULSES["pulses"], "noise": "mocap"})
    return out


#: Seeds of the odometry noise in the two tuning flights (the benchmark uses BENCH_SEED).
TUNING_SEEDS = (11, 12)
BENCH_SEED = 0


#: Large-transient checks of every tuning evaluation: (mass scale, inertia scale) of the plant
#: and the start's offset from the hover set-point (1 m each). A horizontal step on the
#: nominal plant, then climbs and a descent on a plant heavier than the benchmark's (1.2 / 1.25
#: vs 1.1 / 1.15), where a fast attitude loop rides its torque limit and thrust saturates
#: while the vehicle tilts. Each is penalised if it crashes, tilts beyond the cascade's tilt
#: limit or has not settled at the end.
STEP_CASES = (
    ((1.0, 1.0), (0.8, -0.6, 0.0)),
    ((1.2, 1.25), (-0.85, 0.0, -0.52678269)),
    ((1.2, 1.25), (0.6, -0.6, -0.52915026)),
    ((1.2, 1.25), (0.0, 0.6, 0.8)),
)
STEP_DURATION = 5.0
STEP_SETTLED = 0.02   # m


#: Set-point of every step from hover (STEP_CASES and the transient table), m.
STEP_TARGET = (0.0, 0.0, 3.0)


def step_params(scenario_file, plant_scales, offset, duration):
    """``track`` parameters of a step from hover ``offset`` m away from STEP_TARGET on the
    scenario's vehicle with (mass, inertia) ``plant_scales``; the controller's model is the
    nominal vehicle whatever the scales (controllers ignore them)."""
    target = np.array(STEP_TARGET)
    return {"scenario": scenario_file, "reference": "step", "step.initial": list(target + np.array(offset)),
            "step.final": list(STEP_TARGET), "step.time": 0.0, "duration": duration, "pulses": "none",
            "vehicle.mass_scale": plant_scales[0], "vehicle.inertia_scale": plant_scales[1]}


def step_penalty(scenario_file, name, overrides, cases=STEP_CASES):
    """0 when every step response of ``cases`` is clean, else the summed size of the
    violations (a crash counts 1)."""
    track = get_kind("track")
    max_tilt = CONFIGS[name](**(overrides or {})).max_tilt
    penalty = 0.0
    for plant_scales, offset in cases:
        m = track.run({**trial_params(name, overrides),
                       **step_params(scenario_file, plant_scales, offset, STEP_DURATION)}, 0)
        if m["crashed"]:
            penalty += 1.0
            continue
        penalty += max(0.0, m["max_tilt"] - max_tilt) + max(0.0, m["final_error"] - STEP_SETTLED)
    return penalty


def tuning_cost(flights, name, overrides, cases=STEP_CASES):
    """Mean over the tuning flights of the summed per-axis MAE of the *true* position, with
    odometry noise (rotorpy mocap densities) so that gains cannot grow without bound; a
    crash adds 10 m; plus the 1 m step-response penalty (``step_penalty`` over ``cases``)."""
    track = get_kind("track")
    total = 0.0
    for flight, seed in zip(flights, TUNING_SEEDS):
        try:
            m = track.run({**flight, **trial_params(name, overrides)}, seed)
        except ValueError:
            return math.inf
        total += m["mae_x"] + m["mae_y"] + m["mae_z"] + (10.0 if m["crashed"] else 0.0)
    return total / len(flights) + step_penalty(flights[0]["scenario"], name, overrides, cases)


def compass_search(name, flights, budget, start=None, log_every=True, cases=STEP_CASES):
    """Multiplicative compass search over TUNE_KNOBS[name] from ``start`` (TUNE_START).

    Each knob in turn is multiplied by f and by 1/f; a step that lowers the cost by at least
    TUNE_MIN_IMPROVEMENT is kept at once. After a sweep without improvement f <- sqrt(f).
    Stops after ``budget`` evaluations (pairs of tuning flights) or when f < 1.05.
    """
    x = dict(TUNE_START[name] if start is None else start)
    best = tuning_cost(flights, name, x, cases)
    evals = 1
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
                cost = tuning_cost(flights, name, trial, cases)
                evals += 1
                if cost < best * (1.0 - TUNE_MIN_IMPROVEMENT):
                    best, x, improved = cost, trial, True
                    if log_every:
                        print(f"[{name}] eval {evals:3d} cost {best:.5f} {k}={trial[k]:.4g}", flush=True)
                    break
        if not improved:
            factor = math.sqrt(factor)
    return x, best, evals


#: The search runs in two stages with the same budget each: stage 1 checks the horizontal
#: step only, stage 2 continues from its result with every STEP_CASES. Searched from the hand-
#: set start against all four at once, PID and LQR stalled where each gain that improves the
#: tracking costs a penalty in one of the heavy-plant steps (PID was still at 13x its final
#: cost after 92 evaluations).
TUNING_STAGES = (STEP_CASES[:1], STEP_CASES)


def run_tuning(scenario_file, names, budget, ladrc_options=None):
    """Two-stage compass search per controller; ``ladrc_options`` (fixed, not searched)
    select the LADRC variant, e.g. {"eso_order": "full"}."""
    flights = tuning_flights(scenario_file)
    for name in names:
        x = dict(TUNE_START[name])
        if name == "ladrc":
            x.update(ladrc_options or {})
        for stage, cases in enumerate(TUNING_STAGES, start=1):
            print(f"[{name}] stage {stage}: {len(cases)} step case(s)", flush=True)
            x, cost, evals = compass_search(name, flights, budget, start=x, cases=cases)
            print(f"[{name}] stage {stage}: best tuning cost {cost:.5f} after {evals} evaluations",
                  flush=True)
        print(f"\n[{name}] gains:")
        for k, v in x.items():
            print(f"    {k}: {v}" if isinstance(v, str) else f"    {k}: {v:.4g}")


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


def fmt(v, width=8, digits=4):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "n/a".rjust(width)
    return f"{v:{width}.{digits}f}"


def mae(r):
    return [r["mae_x"], r["mae_y"], r["mae_z"]]


def pulse_table(scenario, results, condition):
    header = f"  {'controller':<15}"
    for p in scenario.pulses:
        axes = "".join(a for a, tq in zip("xyz", p.torque) if tq != 0.0) or "f"
        header += f"{f't={p.start:g}s tau_{axes}':>19}"
    print(header)
    for row, res in results.items():
        r = res[condition]
        line = f"  {LABELS[row]:<15}"
        for i in range(1, len(scenario.pulses) + 1):
            peak, rec = r.get(f"pulse{i}_peak"), r.get(f"pulse{i}_recovery")
            rec = "never" if rec is None or math.isnan(rec) else f"{rec:.2f}"
            line += f"{peak:>11.3f} /{rec:>6}" if peak is not None else f"{'n/a':>11} /{'':>6}"
        print(line)


def goals(results, condition):
    ok_all = True
    lad = results.get("ladrc")
    if not lad:
        return ok_all
    lad_mae = mae(lad[condition])
    for i, axis in enumerate("xyz"):
        goal = 0.5 * PAPER_MAE["ladrc"][i]
        ratio = lad_mae[i] / goal
        ok = ratio <= 1.0
        ok_all &= ok
        print(f"  [{condition}] LADRC MAE {axis} <= 0.5 x paper LADRC: {lad_mae[i]:.4f} vs {goal:.4f}  "
              f"ratio {ratio:5.2f}  {'PASS' if ok else 'FAIL'}")
    if "se3" in results:
        for i, axis in enumerate("xyz"):
            se3 = mae(results["se3"][condition])[i]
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
    print()
    print("MAE per axis (m), whole flight")
    print(f"{'controller':<15}|{'ideal x':>8}{'y':>8}{'z':>8} |{'noisy x':>8}{'y':>8}{'z':>8} |"
          f"{'paper x':>8}{'y':>8}{'z':>8} | max|e| ideal x    y      z | crashed | wall s")
    for row, res in results.items():
        mi, mn = res["ideal"], res["noisy"]
        paper = PAPER_MAE.get(row)
        pp = "".join(fmt(p) for p in paper) if paper else " " * 24
        crashed = ",".join(c for c in CONDITIONS if res[c]["crashed"]) or "no"
        wall = res["ideal"]["wall_time"] + res["noisy"]["wall_time"]
        print(f"{LABELS[row]:<15}|{''.join(fmt(v) for v in mae(mi))} |"
              f"{''.join(fmt(v) for v in mae(mn))} |{pp} | "
              f"{mi['max_x']:11.4f}{mi['max_y']:7.4f}{mi['max_z']:7.4f} | {crashed:>7} | {wall:6.1f}")
    print()
    lad = results.get("ladrc")
    if lad:
        print("MAE reduction of LADRC (x, y, z):  ideal | noisy | paper")
        for other in ("pid", "lqr", "se3"):
            if other not in results:
                continue
            line = f"  vs {LABELS[other]:<13}"
            for c in CONDITIONS:
                line += "".join(f"{100.0 * (1.0 - mae(lad[c])[i] / mae(results[other][c])[i]):7.1f}%"
                                for i in range(3)) + " |"
            if other in PAPER_MAE:
                line += "".join(f"{100.0 * (1.0 - PAPER_MAE['ladrc'][i] / PAPER_MAE[other][i]):7.1f}%"
                                for i in range(3))
            print(line)
        print()
    for c in CONDITIONS:
        print(f"Per pulse [{c}]: max error norm (m) / recovery time (s) "
              "[recovered: back within pre-pulse mean error + 2 cm]")
        pulse_table(scenario, results, c)
        print()
    print("Goals")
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
    base = step_params(scenario_file, (1.0, 1.0), (0.0, 0.0, 0.0), TRANSIENT_DURATION)
    for k in ("step.initial", "vehicle.mass_scale", "vehicle.inertia_scale"):
        base.pop(k)
    rows = run_campaign({
        "kind": "track", "settings": base,
        "factors": {
            "row": {"cases": {row: trial_params(*ROWS[row]) for row in names}},
            "plant": {"zip": {"vehicle.mass_scale": [m for m, _ in TRANSIENT_PLANTS],
                              "vehicle.inertia_scale": [j for _, j in TRANSIENT_PLANTS]},
                      "labels": [f"{m:g} / {j:g}" for m, j in TRANSIENT_PLANTS]},
            "offset": {"zip": {"step.initial": [list(np.array(STEP_TARGET) + np.array(o)) for o in offsets]},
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
    parser.add_argument("--budget", type=int, default=240,
                        help="tuning: evaluations (pairs of tuning flights) per controller and stage (default: %(default)s)")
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
        run_tuning(scenario_file, [n for n in names if n in TUNE_KNOBS], args.budget, options)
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
    rows = run_campaign({
        "kind": "track", "settings": settings,
        "factors": {"row": {"cases": {row: trial_params(*ROWS[row]) for row in names}},
                    "noise": ["none", "mocap"]},
        "seeds": {"count": 1, "base": BENCH_SEED}}, args.workers)
    results = {row: {c: next(r for r in rows if r["row"] == row and r["noise"] == level)
                     for c, level in zip(CONDITIONS, ("none", "mocap"))} for row in names}
    report(scenario, results, noise)
    if args.transients:
        print()
        transient_table(scenario_file, names, args.workers)
    return 0


if __name__ == "__main__":
    sys.exit(main())
