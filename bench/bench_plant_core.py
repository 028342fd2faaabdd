#!/usr/bin/env python3
"""Plant-core speed: quad_sim.Simulator vs rotorpy's Multirotor, side by side in one run.

Both simulators fly the same vehicle (the quadstack default mapped to rotorpy's parameter
format) under the same closed-loop geometric controller on two scenarios:

* hover:  hold (0, 0, 3) m;
* circle: radius 2 m at 3 m altitude, one turn every 8 s, starting on the circle at speed.

The controller runs at the control rate (default 250 Hz) and outputs collective thrust + body
moments (quadstack ``WrenchCommand``, rotorpy ``cmd_ctbm``). Physics runs at 1 kHz in both:
quadstack's fixed-step RK4 and rotorpy stepped 1 ms per call (its ``solve_ivp`` RK45). Only
the simulator calls are timed (``Simulator.step`` + reading ``Simulator.state``, and
``Multirotor.step`` which returns the state), not the controller. The simulators advance in
lockstep, one control step each in turn, so load from other processes hits them alike.

For the comparison the vehicle uses ``rotor_inertia = 0`` and ``linear_drag = 0`` (rotorpy
has no gyroscopic rotor term, and its drag is quadratic; it runs with ``aero=False``), so the
two plants model the same physics; the last column is the largest position difference between
the two closed-loop runs, a cross-check of the models.

The goal is >= 20x rotorpy's simulated seconds per wall second at 1 kHz. rotorpy stepped once
per control period (4 ms calls, fewer RK45 steps) is printed for information.

rotorpy is optional (requirements-bench.txt); without it only quadstack is measured.
"""
from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from quad_sim.dynamics import PlantConfig, Simulator
from quad_sim.state import QuadState, WrenchCommand, quaternion_to_rotation_matrix
from quad_sim.vehicle import ROTOR_SPIN, VehicleParams, hover_rotor_speed, load_vehicle, rotor_positions

GOAL = 20.0


def reference(scenario: str, t: float):
    """(position, velocity, acceleration) of the scenario at time t, world ENU."""
    if scenario == "hover":
        return np.array([0.0, 0.0, 3.0]), np.zeros(3), np.zeros(3)
    if scenario == "circle":
        r, w = 2.0, 2.0 * math.pi / 8.0
        c, s = math.cos(w * t), math.sin(w * t)
        return (np.array([r * c, r * s, 3.0]), np.array([-r * w * s, r * w * c, 0.0]),
                np.array([-r * w * w * c, -r * w * w * s, 0.0]))
    raise ValueError(f"unknown scenario {scenario!r}; valid: ['circle', 'hover']")


class GeometricController:
    """Lee-style SE(3) tracking controller on the nominal model (bench driver only)."""

    def __init__(self, p: VehicleParams) -> None:
        self.m = p.mass
        self.g = p.gravity
        self.inertia = np.array(p.inertia)
        wn_pos, wn_att, zeta = 2.5, 15.0, 0.9
        self.kp, self.kd = wn_pos ** 2, 2 * zeta * wn_pos
        self.kr = self.inertia * wn_att ** 2
        self.kw = self.inertia * 2 * zeta * wn_att

    def update(self, pos, vel, rot, omega, ref):
        p_ref, v_ref, a_ref = ref
        f_des = self.m * (self.kp * (p_ref - pos) + self.kd * (v_ref - vel) + a_ref
                          + np.array([0.0, 0.0, self.g]))
        thrust = float(f_des @ rot[:, 2])
        b3 = f_des / np.linalg.norm(f_des)
        b2 = np.cross(b3, np.array([1.0, 0.0, 0.0]))
        b2 /= np.linalg.norm(b2)
        r_des = np.column_stack([np.cross(b2, b3), b2, b3])
        e = r_des.T @ rot - rot.T @ r_des
        e_r = 0.5 * np.array([e[2, 1], e[0, 2], e[1, 0]])
        torque = -self.kr * e_r - self.kw * omega + np.cross(omega, self.inertia * omega)
        return thrust, torque


def rotorpy_params(p: VehicleParams) -> dict:
    pos = rotor_positions(p)
    return {
        "mass": p.true_mass, "Ixx": p.true_inertia[0], "Iyy": p.true_inertia[1],
        "Izz": p.true_inertia[2], "Ixy": 0.0, "Iyz": 0.0, "Ixz": 0.0,
        "num_rotors": 4, "rotor_radius": 0.127,
        "rotor_pos": {f"r{i + 1}": pos[i].copy() for i in range(4)},
        # rotorpy's yaw moment is +dir * k_m * w^2; ours is -spin * k_m * w^2.
        "rotor_directions": -np.array(ROTOR_SPIN), "rI": np.zeros(3),
        "c_Dx": 0.0, "c_Dy": 0.0, "c_Dz": 0.0,
        "k_eta": p.thrust_coefficient, "k_m": p.drag_coefficient,
        "k_d": 0.0, "k_z": 0.0, "k_h": 0.0, "k_flap": 0.0,
        "tau_m": p.motor_time_constant, "rotor_speed_min": p.rotor_speed_min,
        "rotor_speed_max": p.rotor_speed_max, "motor_noise_std": 0.0,
        "k_w": 1, "k_v": 10, "kp_att": 544, "kd_att": 46.64,
    }


def initial(p: VehicleParams, scenario: str):
    pos, vel, _ = reference(scenario, 0.0)
    s = QuadState.at_rest(pos, 0.0, rotor_speeds=[hover_rotor_speed(p)] * 4)
    s.velocity[:] = vel
    return s


class QuadstackRun:
    def __init__(self, p, scenario, control_dt, physics_hz):
        self.ctrl = GeometricController(p)
        self.sim = Simulator(p, PlantConfig(physics_rate_hz=physics_hz), initial_state=initial(p, scenario))
        # Load the compiled kernel (numba's on-disk cache, or compile it) before timing, as a
        # plant node does at start-up; then start again from the initial state.
        self.sim.step(WrenchCommand(p.hover_thrust), control_dt)
        self.sim.reset()
        self.state = self.sim.state
        self.control_dt = control_dt
        self.wall = 0.0

    def step(self, ref):
        s = self.state
        thrust, torque = self.ctrl.update(s.position, s.velocity, s.rotation_matrix(), s.angular_velocity, ref)
        cmd = WrenchCommand(thrust, tuple(torque))
        t0 = time.perf_counter()
        self.sim.step(cmd, self.control_dt)
        self.state = self.sim.state
        self.wall += time.perf_counter() - t0
        return self.state.position


class RotorpyRun:
    def __init__(self, multirotor_cls, p, scenario, control_dt, physics_dt):
        self.ctrl = GeometricController(p)
        s0 = initial(p, scenario)
        self.state = {"x": s0.position.copy(), "v": s0.velocity.copy(), "q": s0.quaternion.copy(),
                      "w": s0.angular_velocity.copy(), "wind": np.zeros(3),
                      "rotor_speeds": s0.rotor_speeds.copy()}
        self.vehicle = multirotor_cls(rotorpy_params(p), initial_state=self.state,
                                      control_abstraction="cmd_ctbm", aero=False, enable_ground=False)
        self.sub = int(round(control_dt / physics_dt))
        self.physics_dt = physics_dt
        self.wall = 0.0

    def step(self, ref):
        s = self.state
        thrust, torque = self.ctrl.update(s["x"], s["v"], quaternion_to_rotation_matrix(s["q"]), s["w"], ref)
        control = {"cmd_thrust": thrust, "cmd_moment": torque}
        t0 = time.perf_counter()
        for _ in range(self.sub):
            s = self.vehicle.step(s, control, self.physics_dt)
        self.wall += time.perf_counter() - t0
        self.state = s
        return s["x"]


def run_scenario(multirotor_cls, p, scenario, duration, control_dt, physics_dt):
    """Fly all simulators in lockstep, one control step each in turn, so that load changes on
    a shared machine hit them alike. Returns speeds (sim s / wall s) and the max position gap."""
    runs = {"quadstack": QuadstackRun(p, scenario, control_dt, 1.0 / physics_dt)}
    if multirotor_cls is not None:
        runs["rotorpy"] = RotorpyRun(multirotor_cls, p, scenario, control_dt, physics_dt)
        runs["rotorpy@ctl"] = RotorpyRun(multirotor_cls, p, scenario, control_dt, control_dt)
    n = int(round(duration / control_dt))
    gap = 0.0
    for k in range(n):
        ref = reference(scenario, k * control_dt)
        pos = {name: np.array(run.step(ref)) for name, run in runs.items()}
        if "rotorpy" in pos:
            gap = max(gap, float(np.linalg.norm(pos["quadstack"] - pos["rotorpy"])))
    speeds = {name: n * control_dt / run.wall for name, run in runs.items()}
    return speeds, gap, runs["quadstack"].sim.crashed


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds per scenario (default 10)")
    parser.add_argument("--control-rate", type=float, default=250.0, help="controller rate, Hz (default 250)")
    parser.add_argument("--physics-rate", type=float, default=1000.0, help="physics rate, Hz (default 1000)")
    parser.add_argument("--scenarios", nargs="+", default=["hover", "circle"], choices=["hover", "circle"])
    parser.add_argument("--vehicle", default=None, help="vehicle YAML (default: packaged vehicle_default.yaml)")
    args = parser.parse_args(argv)

    p = load_vehicle(args.vehicle, rotor_inertia=0.0, linear_drag=(0.0, 0.0, 0.0))
    control_dt = 1.0 / args.control_rate
    physics_dt = 1.0 / args.physics_rate
    try:
        from rotorpy.vehicles.multirotor import Multirotor
    except ImportError as exc:
        Multirotor = None
        print(f"rotorpy is not importable ({exc}); install requirements-bench.txt to compare. "
              f"Measuring quadstack only.\n")

    print(f"vehicle: mass {p.mass} kg, rotor_inertia 0, linear_drag 0; control {args.control_rate:g} Hz, "
          f"physics {args.physics_rate:g} Hz, {args.duration:g} s simulated per scenario")
    print("speed = simulated seconds per wall second (higher is better)\n")
    head = (f"{'scenario':<8} | {'quadstack':>10} | {'rotorpy':>10} | {'ratio':>7} | {'goal':>5} | "
            f"{'ratio/goal':>10} | {'rotorpy@ctl':>11} | {'ratio':>7} | {'max|dp| m':>10}")
    print(head)
    print("-" * len(head))
    ok = True
    for scenario in args.scenarios:
        speeds, gap, crashed = run_scenario(Multirotor, p, scenario, args.duration, control_dt, physics_dt)
        qs = speeds["quadstack"]
        if crashed:
            print(f"warning: quadstack run crashed in scenario {scenario}")
        if Multirotor is None:
            print(f"{scenario:<8} | {qs:>10.2f} | {'n/a':>10} | {'n/a':>7} | {GOAL:>4.0f}x | {'n/a':>10} | "
                  f"{'n/a':>11} | {'n/a':>7} | {'n/a':>10}")
            continue
        rp, rpc = speeds["rotorpy"], speeds["rotorpy@ctl"]
        ratio = qs / rp
        ok &= ratio >= GOAL
        print(f"{scenario:<8} | {qs:>10.2f} | {rp:>10.2f} | {ratio:>6.1f}x | {GOAL:>4.0f}x | {ratio / GOAL:>10.2f} | "
              f"{rpc:>11.2f} | {qs / rpc:>6.1f}x | {gap:>10.2e}")
    print("\nratio = quadstack / rotorpy at the same 1 kHz physics rate; rotorpy@ctl = rotorpy stepped "
          "once per control period (information only).")
    if Multirotor is not None:
        print(f"goal >= {GOAL:.0f}x: {'met' if ok else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
