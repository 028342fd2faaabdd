"""Paper Section 5.3 closed loop (no ROS): the spiral with the four pulses of the shipped
tracking scenario (share/quad_bringup/scenarios/tracking/paper_spiral.yaml), on the uncertain
plant, for every controller."""
import numpy as np
import pytest

from quad_control.closed_loop import tracking_metrics
from quad_control.ladrc import FULL_ORDER_ESO
from quad_control.registry import CONTROLLERS, make_controller
from quad_control.scenario import load_scenario

from quad_bringup.paths import tracking_scenario


@pytest.fixture(scope="module")
def flights():
    sc = load_scenario(tracking_scenario('paper_spiral'))
    out = {}
    for name in sorted(CONTROLLERS):
        log = sc.fly(make_controller(name, sc.vehicle, sc.control_rate_hz))
        out[name] = (log, tracking_metrics(log, sc.pulses))
    log = sc.fly(make_controller("ladrc", sc.vehicle, sc.control_rate_hz, dict(FULL_ORDER_ESO)))
    out["ladrc_full"] = (log, tracking_metrics(log, sc.pulses))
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


def test_ladrc_mae_below_pid_and_lqr_on_every_axis(flights):
    """The paper's Table 4 ordering, with every controller tuned the same way."""
    _, out = flights
    lad = out["ladrc"][1].mae
    for other in ("pid", "lqr"):
        assert np.all(lad < out[other][1].mae), (other, lad, out[other][1].mae)


def test_the_full_order_leso_tracks_but_does_not_reproduce_the_ordering(flights):
    """With the paper's third-order LESO on the output alone (its own tuned gains) LADRC
    tracks the spiral but loses to PID on x and y: the ordering needs the measured rates."""
    _, out = flights
    log, m = out["ladrc_full"]
    assert not log.crashed
    assert np.all(m.mae < 0.01), m.mae
    assert np.all(m.mae[:2] > out["pid"][1].mae[:2]), (m.mae, out["pid"][1].mae)
    assert np.all(m.mae > out["ladrc"][1].mae), (m.mae, out["ladrc"][1].mae)
