"""The scenario file format shared by the bench, the tests and the orchestrator (the shipped
files themselves are tested with them, in quad_bringup)."""
import pytest

from quad_control.scenario import load_scenario, scenario_from_dict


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
