import numpy as np
import pytest

from quad_sim.disturbance import (DisturbanceSchedule, Pulse, load_paper_schedule, load_schedule,
                                  schedule_from_dict)


def test_pulse_is_active_on_half_open_interval_and_pulses_add():
    s = DisturbanceSchedule([Pulse(1.0, 0.5, torque=(0.3, 0.0, 0.0)),
                             Pulse(1.2, 1.0, force=(0.0, 2.0, 0.0), torque=(0.1, 0.0, 0.0))])
    assert np.all(s.wrench_at(0.999)[1] == 0.0)
    np.testing.assert_allclose(s.wrench_at(1.0)[1], [0.3, 0, 0])
    f, t = s.wrench_at(1.3)
    np.testing.assert_allclose(t, [0.4, 0, 0])
    np.testing.assert_allclose(f, [0, 2.0, 0])
    np.testing.assert_allclose(s.wrench_at(1.5)[1], [0.1, 0, 0])
    assert np.all(s.wrench_at(2.2)[0] == 0.0)
    assert s.overlaps(0.9, 1.01) and not s.overlaps(2.2, 3.0) and not s.overlaps(0.0, 1.0)


def test_add_keeps_order():
    s = DisturbanceSchedule()
    s.add(Pulse(5.0, 0.1))
    s.add(Pulse(1.0, 0.1))
    assert [p.start for p in s] == [1.0, 5.0]
    with pytest.raises(ValueError):
        s.add((1.0, 0.1))


def test_paper_schedule_is_four_attitude_torque_pulses():
    s = load_paper_schedule()
    assert len(s) == 4
    for p in s:
        assert p.force == (0.0, 0.0, 0.0)
        assert any(p.torque)
        assert 0.0 < p.start and p.end < 40.0


def test_load_schedule_round_trip(tmp_path):
    path = tmp_path / "d.yaml"
    path.write_text("pulses:\n  - {start: 5.0, duration: 0.2, torque: [0.3, 0, 0], force: [0, 0, 0]}\n")
    s = load_schedule(path)
    assert s.pulses == (Pulse(5.0, 0.2, (0, 0, 0), (0.3, 0, 0)),)


@pytest.mark.parametrize("entry, message", [
    ({"start": 1.0}, r"pulses\[1\]\.duration: missing"),
    ({"start": 1.0, "duration": -0.1}, r"pulses\[1\]\.duration: must be > 0"),
    ({"start": 1.0, "duration": 0.1, "torque": [1, 2]}, r"pulses\[1\]\.torque"),
    ({"start": "soon", "duration": 0.1}, r"pulses\[1\]\.start"),
    ({"start": 1.0, "duration": 0.1, "moment": [0, 0, 1]}, r"pulses\[1\].*moment.*valid"),
])
def test_schedule_errors_name_entry_and_field(entry, message):
    data = {"pulses": [{"start": 0.0, "duration": 1.0}, entry]}
    with pytest.raises(ValueError, match=message):
        schedule_from_dict(data, source="test.yaml")


def test_schedule_rejects_unknown_top_level_key(tmp_path):
    path = tmp_path / "d.yaml"
    path.write_text("pulse: []\n")
    with pytest.raises(ValueError, match=r"pulse.*valid: \['pulses'\]"):
        load_schedule(path)
