"""config/controllers.yaml is the config dataclasses' defaults, key for key."""
import dataclasses
import os

import yaml

from quad_control.registry import (CONFIGS, CONTROLLERS, config_from_parameters,
                                   default_parameters_yaml, make_controller, parameter_table)
from quad_sim.vehicle import load_vehicle

PARAMS_FILE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                           "config", "controllers.yaml")


def test_params_file_matches_dataclass_defaults():
    with open(PARAMS_FILE, encoding="utf-8") as fh:
        data = yaml.safe_load(fh)
    params = data["controller"]["ros__parameters"]
    expected = {spec.key: spec.default for name in CONTROLLERS for spec in parameter_table(name)}
    assert set(params) == set(expected)
    for key, value in expected.items():
        assert params[key] == value, key
        assert type(params[key]) is type(value) or isinstance(value, float), key


def test_params_file_is_the_generated_text():
    with open(PARAMS_FILE, encoding="utf-8") as fh:
        assert fh.read() == default_parameters_yaml()


def test_every_field_has_unit_and_description():
    for name in CONTROLLERS:
        table = parameter_table(name)
        assert [s.field for s in table] == [f.name for f in dataclasses.fields(CONFIGS[name])]
        for spec in table:
            assert spec.key == f"{name}.{spec.field}"
            assert spec.unit and spec.description, spec.key


def test_config_from_parameters_ignores_other_controllers():
    params = {"pid.kp_xy": 9.0, "lqr.q_pos_xy": 1.0, "max_tilt": 0.5}
    cfg = config_from_parameters("pid", params)
    assert cfg.kp_xy == 9.0 and cfg.max_tilt == 0.5
    ctrl = make_controller("pid", load_vehicle(), config=dataclasses.asdict(cfg))
    assert ctrl.config == cfg
