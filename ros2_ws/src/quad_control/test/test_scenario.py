"""The scenario file format shared by the bench, the tests and the orchestrator."""
import numpy as np
import pytest
import yaml

from quad_control.scenario import SCENARIO_KEYS, load_scenario, scenario_from_dict


def test_paper_scenario_loads(paper_scenario_path):
    sc = load_scenario(paper_scenario_path)
    assert sc.vehicle.mass_scale > 1.0 and sc.vehicle.inertia_scale > 1.0
    assert sc.control_rate_hz == 250.0
    assert len(sc.pulses) == 4
    # Pulses on roll, pitch and yaw, all inside the flight.
    axes = np.array([np.abs(p.torque) > 0 for p in sc.pulses]).any(axis=0)
    assert axes.all()
    assert all(0.0 < p.start and p.end < sc.spiral.duration for p in sc.pulses)
    ref = sc.reference()
    np.testing.assert_allclose(ref(0.0).position, [5.0, 0.0, 3.0])
    sim = sc.simulator(ref)
    np.testing.assert_allclose(sim.state.position, [5.0, 0.0, 3.0])


def test_keys_are_documented_in_the_file(paper_scenario_path):
    with open(paper_scenario_path, encoding="utf-8") as fh:
        text = fh.read()
    header = "".join(line for line in text.splitlines(True) if line.startswith("#"))
    for key in SCENARIO_KEYS:
        assert f"{key}:" in header
    assert set(yaml.safe_load(text)) == set(SCENARIO_KEYS)


def test_unknown_keys_are_rejected():
    with pytest.raises(ValueError) as exc:
        scenario_from_dict({"vehicle": {}, "spirals": {}})
    assert "spirals" in str(exc.value) and "control_rate_hz" in str(exc.value)
    with pytest.raises(ValueError):
        scenario_from_dict({"spiral": {"radius_m": 2.0}})
    with pytest.raises(ValueError):
        scenario_from_dict({"vehicle": {"mass_scal": 1.1}})
    with pytest.raises(ValueError):
        scenario_from_dict({"disturbances": {"pulses": [{"start": 1.0}]}})


def test_vehicle_file_is_relative_to_the_scenario(tmp_path):
    (tmp_path / "v.yaml").write_text("mass: 2.0\n")
    (tmp_path / "s.yaml").write_text("vehicle: {file: v.yaml, mass_scale: 1.2}\n"
                                     "spiral: {duration: 20.0}\n")
    sc = load_scenario(tmp_path / "s.yaml")
    assert sc.vehicle.mass == 2.0 and sc.vehicle.mass_scale == 1.2
    assert sc.spiral.duration == 20.0 and len(sc.pulses) == 0
