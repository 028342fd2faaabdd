"""Conformance and behaviour tests of DAMT-PSO, AISL-PSO and HAMT-AISL-PSO.

Every test runs the three optimisers through the registry on small analytic
objectives with known optima, plus the swarm building blocks they share, and
one check on the real path cost of the small map.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from quad_planner.optimizers import OPTIMIZERS, get_optimizer
from quad_planner.optimizers import aisl_pso, damt_pso, hamt_aisl_pso
from quad_planner.optimizers import swarm_common as sc

VARIANTS = ("damt_pso", "aisl_pso", "hamt_aisl_pso")
PAPER_POPULATION = {"damt_pso": 120, "aisl_pso": 150, "hamt_aisl_pso": 180}


class Shifted:
    """Box-bounded test function with a known minimiser ``shift`` (cost 0 there).

    Records every batch it is asked to evaluate, so tests can check bounds and
    the evaluation budget.
    """

    def __init__(self, kind: str, dim: int, seed: int = 1, half_width: float = 5.12, shift=None):
        self.kind, self.dim = kind, dim
        self.lower = np.full(dim, -half_width)
        self.upper = np.full(dim, half_width)
        rng = np.random.default_rng(seed)
        self.shift = rng.uniform(-0.6 * half_width, 0.6 * half_width, dim) if shift is None else np.asarray(shift, float)
        self.batches: list = []

    def evaluate(self, X):
        X = np.asarray(X, dtype=float)
        self.batches.append(X.copy())
        Z = X - self.shift
        if self.kind == "sphere":
            return np.sum(Z ** 2, axis=1)
        if self.kind == "rastrigin":
            return 10.0 * self.dim + np.sum(Z ** 2 - 10.0 * np.cos(2 * np.pi * Z), axis=1)
        raise AssertionError(self.kind)


def run(name, objective, seed=0, **changes):
    minimize, Config = get_optimizer(name)
    config = dataclasses.replace(Config(), **changes) if changes else Config()
    return minimize(objective, config, np.random.default_rng(seed))


# --------------------------------------------------------------------------
# registry and configuration
# --------------------------------------------------------------------------
@pytest.mark.parametrize("name", VARIANTS)
def test_registered_with_paper_budget(name):
    minimize, Config = OPTIMIZERS[name]
    module = {"damt_pso": damt_pso, "aisl_pso": aisl_pso, "hamt_aisl_pso": hamt_aisl_pso}[name]
    assert minimize is module.minimize and Config is module.Config
    cfg = Config()
    assert cfg.max_iterations == 50
    assert cfg.population_size == PAPER_POPULATION[name]
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.max_iterations = 3


def test_hamt_defaults_match_algorithm_1():
    # The schedules (n_subswarms, inertia range, migration, restarts, ...) are the train-split
    # tuning's (tests/test_tune_planner.py holds them to bench/tuning/tuning_result.json).
    cfg = hamt_aisl_pso.Config()
    assert cfg.population_size % cfg.n_subswarms == 0
    assert cfg.w_min <= cfg.parameter_prior_end[0] < cfg.parameter_prior_start[0] <= cfg.w_max
    assert cfg.initial_topologies == ("ring", "star", "full", "dynamic", "mesh")
    assert cfg.strategies == ("standard", "quantum", "levy", "comprehensive", "hybrid")


@pytest.mark.parametrize("module, field, value", [
    (damt_pso, "initial_topologies", ("ring", "torus")),
    (hamt_aisl_pso, "initial_topologies", ("hypercube",)),
    (hamt_aisl_pso, "strategies", ("standard", "annealing")),
    (aisl_pso, "strategies", ("quantum", "firefly")),
])
def test_unknown_names_raise_listing_valid(module, field, value):
    with pytest.raises(ValueError) as err:
        module.Config(**{field: value})
    valid = sc.TOPOLOGIES if field == "initial_topologies" else sc.STRATEGIES
    for name in valid:
        assert name in str(err.value)


@pytest.mark.parametrize("module, changes", [
    (hamt_aisl_pso, {"max_iterations": 0}),
    (hamt_aisl_pso, {"population_size": 8, "n_subswarms": 5}),
    (hamt_aisl_pso, {"w_min": 0.9, "w_max": 0.2}),
    (hamt_aisl_pso, {"restart_fraction": 1.5}),
    (hamt_aisl_pso, {"parameter_prior_start": (2.0, 2.0, 1.0, 0.2, 0.3, 0.02)}),
    (damt_pso, {"credit_decay": 1.0}),
    (damt_pso, {"population_size": 3}),
    (aisl_pso, {"strategies": ("levy", "levy")}),
    (aisl_pso, {"velocity_clamp": 0.0}),
])
def test_invalid_configs_rejected(module, changes):
    with pytest.raises(ValueError):
        module.Config(**changes)


# --------------------------------------------------------------------------
# contract: determinism, bounds, convergence, budget
# --------------------------------------------------------------------------
@pytest.mark.parametrize("name", VARIANTS)
def test_same_seed_same_result_and_seed_matters(name):
    a = run(name, Shifted("rastrigin", 6), seed=11, max_iterations=15)
    b = run(name, Shifted("rastrigin", 6), seed=11, max_iterations=15)
    c = run(name, Shifted("rastrigin", 6), seed=12, max_iterations=15)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.convergence, b.convergence)
    assert a.cost == b.cost and a.nfev == b.nfev
    assert not np.array_equal(a.x, c.x)


@pytest.mark.parametrize("name", VARIANTS)
def test_every_evaluated_point_is_inside_the_box(name):
    # The unconstrained minimiser lies outside the box, so particles press
    # against the walls all run long.
    f = Shifted("sphere", 4, shift=[9.0, -9.0, 0.5, 7.0])
    res = run(name, f, seed=3, max_iterations=30)
    X = np.concatenate(f.batches)
    assert np.all(X >= f.lower) and np.all(X <= f.upper)
    assert np.all(res.x >= f.lower) and np.all(res.x <= f.upper)
    # The constrained optimum is the projection of the shift onto the box.
    np.testing.assert_allclose(res.x, np.clip(f.shift, f.lower, f.upper), atol=0.05)


@pytest.mark.parametrize("name", VARIANTS)
def test_convergence_curve_and_result_consistent(name):
    f = Shifted("rastrigin", 5)
    res = run(name, f, seed=5, max_iterations=25)
    assert res.nit == 25 and res.convergence.shape == (25,)
    assert np.all(np.diff(res.convergence) <= 0.0)
    assert res.convergence[-1] == res.cost
    assert res.cost == pytest.approx(float(f.evaluate(res.x[None])[0]), abs=0.0)
    # Nothing better than the reported best was ever evaluated.
    assert res.cost <= min(float(f.evaluate(b).min()) for b in f.batches[:-1])
    assert res.success and isinstance(res.message, str) and res.message


@pytest.mark.parametrize("name", VARIANTS)
@pytest.mark.parametrize("iterations", [1, 2, 13])
def test_nfev_is_exactly_the_budget(name, iterations):
    f = Shifted("sphere", 3)
    res = run(name, f, seed=0, max_iterations=iterations, population_size=20)
    assert res.nfev == 20 * iterations
    assert sum(len(b) for b in f.batches) == res.nfev
    # One batched call per iteration, each on the whole population.
    assert [len(b) for b in f.batches] == [20] * iterations


@pytest.mark.parametrize("name", VARIANTS)
def test_finds_shifted_sphere(name):
    f = Shifted("sphere", 5, seed=4)
    res = run(name, f, seed=0)
    assert res.cost < 1e-2
    np.testing.assert_allclose(res.x, f.shift, atol=0.1)


@pytest.mark.parametrize("name", VARIANTS)
def test_finds_global_minimum_of_shifted_rastrigin_2d(name):
    # Rastrigin has a local minimum near every integer offset; only the global
    # one has cost < 1 (the next best is about 1.0).
    successes = 0
    for seed in range(3):
        f = Shifted("rastrigin", 2, seed=seed)
        res = run(name, f, seed=seed)
        successes += res.cost < 1e-3 and np.allclose(res.x, f.shift, atol=1e-2)
    assert successes == 3


@pytest.mark.parametrize("name", VARIANTS)
def test_nan_costs_do_not_poison_the_search(name):
    class Holey(Shifted):
        def evaluate(self, X):
            c = super().evaluate(X)
            return np.where(X[:, 0] > 2.0, np.nan, c)

    res = run(name, Holey("sphere", 3, shift=[0.5, 0.5, 0.5]), seed=2, max_iterations=20)
    assert np.isfinite(res.cost) and res.x[0] <= 2.0 and res.cost < 0.1


@pytest.mark.parametrize("name", VARIANTS)
def test_history_per_iteration(name):
    res = run(name, Shifted("rastrigin", 4), seed=1, max_iterations=12)
    assert res.history["mean_cost"].shape == (12,)
    if "strategy_counts" in res.history:
        counts = res.history["strategy_counts"]
        assert counts.shape[0] == 12 and np.all(counts.sum(axis=1) == PAPER_POPULATION[name])
        probs = res.history["strategy_probabilities"]
        np.testing.assert_allclose(probs.sum(axis=1), 1.0)
    if "topology" in res.history:
        assert res.history["topology"].shape[0] == 12
        assert set(res.history["topology"].ravel()) <= set(sc.TOPOLOGIES)


def test_damt_regroups_and_switches_topologies():
    # The settings before the train-split tuning, under which seed 4 stagnates on this function.
    before = dict(n_subswarms=4, regroup_period=5, w_start=0.9, w_end=0.4, c1=1.5, c2=1.5,
                  velocity_clamp=0.2, stagnation_limit=3)
    res = run("damt_pso", Shifted("rastrigin", 8), seed=4, **before)
    assert res.history["regroups"] == list(range(5, 50, 5))
    reasons = set(res.history["topology_reason"][1:].ravel())
    assert "stagnation" in reasons
    switched = res.history["topology"][1:] != res.history["topology"][:-1]
    assert switched.any()


def test_aisl_credit_assignment_shifts_probabilities():
    res = run("aisl_pso", Shifted("sphere", 10), seed=0)
    probs = res.history["strategy_probabilities"]
    np.testing.assert_allclose(probs[0], 0.2)
    assert np.ptp(probs[-1]) > 0.05      # the learner discriminates by the end
    assert np.all(probs >= aisl_pso.Config().strategy_min_probability - 1e-12)


def test_aisl_strategy_subset():
    res = run("aisl_pso", Shifted("sphere", 3), seed=0, strategies=("quantum", "levy"), max_iterations=10)
    assert res.history["strategy_names"] == ("quantum", "levy")
    assert res.history["strategy_counts"].shape == (10, 2)


# --------------------------------------------------------------------------
# shared building blocks
# --------------------------------------------------------------------------
def _brute_neighbours(topology, n):
    cols = int(np.ceil(np.sqrt(n)))
    out = []
    for i in range(n):
        if topology == "ring":
            nb = {(i - 1) % n, i, (i + 1) % n}
        elif topology == "mesh":
            nb = {i, (i - 1) % n, (i + 1) % n, (i - cols) % n, (i + cols) % n}
        elif topology == "star":
            nb = set(range(n)) if i == 0 else {0, i}
        else:
            nb = set(range(n))
        out.append(nb)
    return out


@pytest.mark.parametrize("topology", ["ring", "mesh", "star", "full"])
def test_informant_best_matches_definition(topology):
    rng = np.random.default_rng(0)
    cost = rng.random(36)
    got = sc.informant_best(topology, cost, rng)
    for i, nb in enumerate(_brute_neighbours(topology, 36)):
        assert got[i] == min(nb, key=lambda j: cost[j])


def test_dynamic_topology_is_random_but_seeded():
    cost = np.random.default_rng(0).random(30)
    a = sc.informant_best("dynamic", cost, np.random.default_rng(5))
    b = sc.informant_best("dynamic", cost, np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)
    # Each particle's informant is never worse than the particle itself.
    assert np.all(cost[a] <= cost)
    draws = {tuple(sc.informant_best("dynamic", cost, np.random.default_rng(s))) for s in range(5)}
    assert len(draws) > 1


def test_unknown_topology_lists_valid_names():
    with pytest.raises(ValueError, match="ring, star, full, dynamic, mesh"):
        sc.informant_best("hypercube", np.zeros(4), np.random.default_rng(0))


def test_levy_steps_heavy_tailed_and_seeded():
    a = sc.levy_steps(np.random.default_rng(1), 200_000)
    b = sc.levy_steps(np.random.default_rng(1), 200_000)
    np.testing.assert_array_equal(a, b)
    assert abs(np.median(a)) < 0.02
    # Far more mass beyond 5 median absolute deviations than a Gaussian has.
    mad = np.median(np.abs(a))
    assert np.mean(np.abs(a) > 5 * mad) > 0.02
    assert np.max(np.abs(a)) <= 20.0
    with pytest.raises(ValueError):
        sc.levy_steps(np.random.default_rng(0), 3, exponent=2.5)


def test_diversity_scale():
    rng = np.random.default_rng(0)
    lo, hi = np.zeros(20), np.full(20, 50.0)
    assert sc.swarm_diversity(rng.uniform(lo, hi, (400, 20)), lo, hi) == pytest.approx(0.289, abs=0.01)
    assert sc.swarm_diversity(np.full((10, 20), 3.0), lo, hi) == pytest.approx(0.0, abs=1e-12)


def test_group_diversity_matches_per_group():
    rng = np.random.default_rng(1)
    lo, hi = np.full(5, -2.0), np.full(5, 3.0)
    X = rng.uniform(lo, hi, (23, 5))
    X[17:] = 0.5  # a collapsed group
    offsets = np.array([0, 8, 17])
    expected = [sc.swarm_diversity(X[a:b], lo, hi) for a, b in zip(offsets, [8, 17, 23])]
    np.testing.assert_allclose(sc.group_diversity(X, lo, hi, offsets), expected, atol=1e-12)


def test_comprehensive_exemplars_follow_tournament_winners():
    rng = np.random.default_rng(3)
    cost = np.arange(10, dtype=float)
    ex = sc.comprehensive_exemplars(cost, np.full(10, 1.0), 6, rng)
    rows = np.arange(10)[:, None]
    # With learning probability 1, every coordinate comes from another particle.
    assert np.all(ex != rows)
    ex0 = sc.comprehensive_exemplars(cost, np.zeros(10), 6, rng)
    # With probability 0 exactly one coordinate per particle still learns.
    assert np.all((ex0 != rows).sum(axis=1) == 1)
    sub = sc.comprehensive_exemplars(cost, np.full(10, 1.0), 6, rng, rows=np.array([2, 7]))
    assert sub.shape == (2, 6) and np.all(sub[0] != 2) and np.all(sub[1] != 7)


def test_strategy_learner_prefers_successful_strategy():
    learner = sc.StrategyLearner(3, window=4, min_probability=0.05)
    strategy = np.repeat([0, 1, 2], 10)
    for _ in range(6):
        learner.record(strategy, strategy == 2)
    p = learner.probabilities
    assert p.sum() == pytest.approx(1.0)
    assert p[2] > 0.6 and p[0] >= 0.05 and p[1] >= 0.05
    new = learner.reselect(strategy, strategy == 2, np.random.default_rng(0), 1.0)
    assert np.all(new[strategy == 2] == 2)      # winners keep their strategy
    assert np.mean(new[strategy != 2] == 2) > 0.5


def test_memory_banks():
    lo, hi = np.zeros(2), np.ones(2)
    mem = sc.MemoryBanks(lo, hi, size=3)
    X = np.array([[0.1, 0.1], [0.1, 0.1], [0.9, 0.9], [0.5, 0.5], [0.2, 0.1]])
    mem.update(X, np.array([1.0, 1.0, 3.0, 2.0, 0.5]), improved_global=X[4])
    np.testing.assert_array_equal(mem.elite_cost, [0.5, 1.0, 2.0])   # duplicate dropped
    assert mem.recent_x.shape == (1, 2)
    assert mem.diverse_x.shape[0] >= 2
    # The diverse bank starts from the best point and adds the farthest one.
    np.testing.assert_array_equal(mem.diverse_x[0], [0.2, 0.1])


# --------------------------------------------------------------------------
# the real path cost
# --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def small_cost():
    from quad_planner.cost import PathCost
    from quad_planner.problem import load_map
    return PathCost(load_map("small"))


@pytest.mark.parametrize("name", VARIANTS)
def test_collision_free_path_on_small_map(name, small_cost):
    res = run(name, small_cost, seed=0)
    waypoints = small_cost.decode(res.x)
    terms = small_cost.terms(waypoints[None])
    assert terms.feasible[0]
    assert terms.min_clearance[0] > 0.0
    np.testing.assert_allclose(waypoints[0], small_cost.problem.start)
    np.testing.assert_allclose(waypoints[-1], small_cost.problem.goal)
    assert res.cost == pytest.approx(terms.cost[0])
    assert res.cost < small_cost.penalty
