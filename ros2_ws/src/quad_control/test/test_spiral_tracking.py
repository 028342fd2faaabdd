"""Paper Section 5.3 closed loop (no ROS): the spiral with the four pulses of
bench/scenarios/paper_spiral.yaml, on the uncertain plant, for every controller."""
import numpy as np
import pytest

from quad_control.closed_loop import tracking_metrics
from quad_control.ladrc import REDUCED_ESO
from quad_control.registry import CONTROLLERS, make_controller
from quad_control.scenario import load_scenario


@pytest.fixture(scope="module")
def flights(paper_scenario_path):
    sc = load_scenario(paper_scenario_path)
    out = {}
    for name in sorted(CONTROLLERS):
        log = sc.fly(make_controller(name, sc.vehicle, sc.control_rate_hz))
        out[name] = (log, tracking_metrics(log, sc.pulses))
    log = sc.fly(make_controller("ladrc", sc.vehicle, sc.control_rate_hz, dict(REDUCED_ESO)))
    out["ladrc_reduced"] = (log, tracking_metrics(log, sc.pulses))
    return sc, out


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_every_controller_tracks_the_spiral(flights, name):
    sc, out = flights
    log, m = out[name]
    assert not log.crashed, log.crash_reason
    assert log.t[-1] == pytest.approx(sc.spiral.duration - 1.0 / sc.control_rate_hz)
    assert np.all(m.mae < 0.1), m.mae
    assert np.all(m.max_error < 0.5), m.max_error


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_pulses_visibly_upset_every_controller(flights, name):
    sc, out = flights
    log, m = out[name]
    for pulse, resp in zip(sc.pulses, m.pulses):
        if abs(pulse.torque[0]) + abs(pulse.torque[1]) > 0.0:
            # The peak stands well out of the tracking error just before the pulse.
            assert resp.max_error > 2.0 * resp.baseline + 0.005, (pulse, resp)
        else:   # yaw pulse: shows in the heading
            window = (log.t >= pulse.start) & (log.t < resp.window_end)
            assert np.abs(log.euler[window, 2]).max() > 0.05


@pytest.mark.xfail(strict=True, reason=(
    "paper Table 4 not reproduced against PID on x and y: with the same tuning effort "
    "(bench_tracking.py --tune) the PID tracks x/y about 30 % better than LADRC "
    "(MAE x 2.0 vs 2.9 mm, y 2.1 vs 3.1 mm); LADRC wins on z and against LQR. The reduced-order "
    "observer option does reproduce it (test below) but its tuned gains crash a 1 m diagonal step"))
def test_ladrc_mae_below_pid_and_lqr_on_every_axis(flights):
    _, out = flights
    lad = out["ladrc"][1].mae
    for other in ("pid", "lqr"):
        assert np.all(lad < out[other][1].mae), (other, lad, out[other][1].mae)


def test_ladrc_mae_below_lqr_on_every_axis_and_below_pid_on_z(flights):
    """The part of the paper's ordering that does reproduce."""
    _, out = flights
    lad = out["ladrc"][1].mae
    assert np.all(lad < out["lqr"][1].mae), (lad, out["lqr"][1].mae)
    assert lad[2] < out["pid"][1].mae[2], (lad, out["pid"][1].mae)


def test_ladrc_with_the_reduced_order_observer_beats_pid_and_lqr_on_every_axis(flights):
    """The paper's ordering does hold for LADRC whose observers also use the measured rates
    (eso_order 'reduced', its own gains from the same tuning search)."""
    _, out = flights
    log, m = out["ladrc_reduced"]
    assert not log.crashed
    for other in ("pid", "lqr", "ladrc"):
        assert np.all(m.mae < out[other][1].mae), (other, m.mae, out[other][1].mae)
