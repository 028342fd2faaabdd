"""The controller tuning's training set (quad_control/config/tuning_flights.yaml) is disjoint
from the flights the claims are measured on: the benchmark (paper_table4, the same flight as
bench/bench_tracking.py), the tracking_robustness grid and the tracking_uncertainty conditions. Compared on the flights as the
track trial builds them (reference, true plant, pulses), not on their parameter spelling."""
from __future__ import annotations

import dataclasses

import pytest

from quad_campaign.spec import load_campaign
from quad_campaign.trials import _track_flight, get_kind
from quad_control.tuning import load_training_set

#: Parameters that choose the controller or the sensing, not the flight itself.
NOT_THE_FLIGHT = ("controller", "gains_preset", "noise")
TEST_CAMPAIGNS = ("paper_table4", "tracking_robustness", "tracking_uncertainty")


def flight_of(params: dict, seed: int):
    return _track_flight({"controller": "pid", **params}, seed)


def plant(flight) -> tuple:
    v = flight.vehicle
    return (v.mass_scale, v.inertia_scale, v.motor_time_constant_scale, v.thrust_coefficient_scale,
            v.drag_coefficient_scale, v.com_offset)


def reference(flight) -> tuple:
    ref = flight.reference
    config = getattr(ref, "config", None)
    if config is not None:   # a spiral: its geometry and timing
        return ("spiral",) + tuple(sorted(dataclasses.asdict(config).items()))
    return (type(ref).__name__, repr(ref.start), round(flight.duration, 9))


def spiral_geometry(flight):
    c = getattr(flight.reference, "config", None)
    return None if c is None else (c.radius, c.turns, c.z_start, c.z_end)


def pulse_shapes(flight) -> set:
    """(duration, force, torque) of every pulse: its shape, whatever its (jittered) start."""
    pulses = flight.schedule.pulses if flight.schedule is not None else ()
    return {(round(p.duration, 9), p.force, p.torque) for p in pulses}


@pytest.fixture(scope="module")
def test_flights():
    seen, flights = set(), []
    for name in TEST_CAMPAIGNS:
        camp = load_campaign(name)
        for trial in camp.trials():
            key = tuple(sorted((k, repr(v)) for k, v in trial.params.items()
                               if k not in NOT_THE_FLIGHT and not k.startswith(("gains.", "noise."))))
            if key in seen:
                continue
            seen.add(key)
            flights.append((name, trial.seed, flight_of(trial.params, trial.seed)))
    return flights


def test_the_training_set_is_well_formed_and_spans_the_stated_conditions():
    training = load_training_set()
    kind = get_kind("track")
    for flight in training.flights:
        kind.validate({"controller": "lqr", **flight.params})
    built = [flight_of(f.params, f.seed) for f in training.tracking]
    assert {type(f.reference).__name__ for f in built} >= {"Spiral", "PathReference", "Hover"}
    masses = [f.vehicle.mass_scale for f in built]
    assert min(masses) < 1.0 < max(masses)
    assert max(f.vehicle.motor_time_constant_scale for f in built) > 1.2
    assert any(f.latency_steps for f in built) and all(f.noise is not None for f in built)


def test_no_training_flight_is_a_benchmark_or_test_flight(test_flights):
    training = load_training_set()
    test_plants = {plant(f) for _, _, f in test_flights}
    test_references = {reference(f) for _, _, f in test_flights}
    test_geometries = {spiral_geometry(f) for _, _, f in test_flights} - {None}
    test_pulses = set().union(*(pulse_shapes(f) for _, _, f in test_flights))
    test_seeds = {seed for _, seed, f in test_flights if f.noise is not None or f.schedule is not None}
    assert len(test_flights) > 50 and test_pulses and test_plants
    for item in training.flights:
        flight = flight_of(item.params, item.seed)
        assert plant(flight) not in test_plants, (item.name, plant(flight))
        assert reference(flight) not in test_references, item.name
        assert spiral_geometry(flight) not in test_geometries, (item.name, spiral_geometry(flight))
        shared = pulse_shapes(flight) & test_pulses
        assert not shared, (item.name, shared)
        if flight.noise is not None:
            assert item.seed not in test_seeds, (item.name, item.seed)
