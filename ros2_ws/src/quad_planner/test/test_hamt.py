"""HAMT-AISL-PSO specifics: Algorithm 1's rules, the learners and the history."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from quad_planner.optimizers import hamt_aisl_pso as hamt
from quad_planner.optimizers import swarm_common as sc


class Rastrigin:
    def __init__(self, dim=8, seed=0):
        self.dim = dim
        self.lower, self.upper = np.full(dim, -5.12), np.full(dim, 5.12)
        self.shift = np.random.default_rng(seed).uniform(-3, 3, dim)
        self.batches = []

    def evaluate(self, X):
        self.batches.append(np.array(X, copy=True))
        Z = X - self.shift
        return 10.0 * self.dim + np.sum(Z ** 2 - 10.0 * np.cos(2 * np.pi * Z), axis=1)


class Plateau:
    """Constant cost: the global best can never improve, so the swarm stagnates."""

    dim = 4
    lower, upper = np.zeros(4), np.ones(4)

    def __init__(self):
        self.batches = []

    def evaluate(self, X):
        self.batches.append(np.array(X, copy=True))
        return np.ones(len(X))


def run(objective, seed=0, **changes):
    return hamt.minimize(objective, dataclasses.replace(hamt.Config(), **changes), np.random.default_rng(seed))


#: Alg. 1's structure as the paper states it (5 subswarms of 36, half of each on its primary
#: strategy); the tuned defaults (bench/tune_planner.py) use 6 subswarms and a smaller share.
PAPER_STRUCTURE = {"n_subswarms": 5, "primary_strategy_fraction": 0.5}


@pytest.fixture(scope="module")
def rastrigin_run():
    return run(Rastrigin(), seed=3, **PAPER_STRUCTURE)


def test_initial_assignment_follows_algorithm_1():
    cfg = dataclasses.replace(hamt.Config(), **PAPER_STRUCTURE)
    codes, primary = hamt._assign_strategies(cfg, [36] * 5)
    for s in range(5):
        block = codes[36 * s: 36 * (s + 1)]
        # Line 8: the subswarm's strategy is S[s mod 5] for its primary half ...
        assert np.all(block[:18] == s) and np.all(primary[36 * s: 36 * s + 18])
        # ... and SelectStrategy(s, i) spreads the learners over all strategies.
        assert set(block[18:]) == set(range(5)) and not primary[36 * s + 18: 36 * (s + 1)].any()


def test_history_shapes_and_initial_row(rastrigin_run):
    h = rastrigin_run.history
    nit, n_sub = 50, 5
    assert h["topology"].shape == (nit, n_sub) and h["topology_reason"].shape == (nit, n_sub)
    assert list(h["topology"][0]) == ["ring", "star", "full", "dynamic", "mesh"]
    assert set(h["topology_reason"][0]) == {"initial"}
    assert h["parameters"].shape == (nit, n_sub, 6) and h["parameter_names"] == hamt.PARAMETER_NAMES
    assert np.all(np.isnan(h["parameters"][0])) and np.all(np.isfinite(h["parameters"][1:]))
    assert h["strategy_counts"].shape == (nit, 5) and np.all(h["strategy_counts"].sum(axis=1) == 180)
    np.testing.assert_array_equal(h["strategy_counts"][0], [36] * 5)
    assert np.all(np.isfinite(h["td_error"][1:]))
    assert h["q_table"].shape == (sc.N_TOPOLOGY_STATES, 5)


def test_rl_parameters_stay_in_their_ranges(rastrigin_run):
    low, high = hamt.Config().parameter_bounds()
    P = rastrigin_run.history["parameters"][1:]
    assert np.all(P >= low - 1e-12) and np.all(P <= high + 1e-12)
    # Inertia spans the paper's [0.2, 0.8] range decreasingly on average.
    w = P[..., 0].mean(axis=1)
    assert w[:5].mean() > w[-5:].mean()


def test_topology_rules_of_lines_18_19(rastrigin_run):
    h = rastrigin_run.history
    theta = hamt.Config().diversity_threshold
    topo, reason, div = h["topology"], h["topology_reason"], h["diversity"]
    for k in range(1, 50):
        # The rule at iteration k uses the diversity measured after iteration k-1.
        high = div[k - 1] > theta
        assert np.all(topo[k][high] == "ring") and np.all(reason[k][high] == "diversity")
        assert np.all(topo[k][reason[k] == "stagnation"] == "full")
    used = set(reason[1:].ravel())
    assert {"diversity", "stagnation", "q_learning"} <= used


def test_migration_fires_every_interval(rastrigin_run):
    cfg = hamt.Config()
    h = rastrigin_run.history
    assert h["migrations"] == list(range(cfg.migration_interval, 50, cfg.migration_interval))
    assert 0 < h["n_migrated"] <= PAPER_STRUCTURE["n_subswarms"] * len(h["migrations"])


def test_migration_interval_is_configurable():
    res = run(Rastrigin(4), max_iterations=12, migration_interval=4)
    assert res.history["migrations"] == [4, 8]


def test_restart_fires_after_global_stagnation():
    f = Plateau()
    res = run(f, max_iterations=30, restart_stagnation=8, restart_fraction=0.3)
    # The global best stalls from iteration 1 on; "stalled for more than 8"
    # first holds at iteration 9, and the counter restarts after each restart.
    assert res.history["restarts"] == [9, 18, 27]
    assert res.history["n_restarted"] == 3 * 54          # 30 % of 180
    assert res.nfev == 30 * 180                          # restarts stay in the budget


def test_restarted_particles_start_at_elite_memory():
    f = Plateau()
    res = run(f, max_iterations=11, restart_noise=1e-6, restart_stagnation=8, restart_fraction=0.3)
    assert res.history["restarts"] == [9]
    # On a plateau the elite bank holds the first distinct points evaluated, all
    # in the initial population; the 54 restarted particles are evaluated at
    # iteration 10 essentially on top of them.
    elite_candidates = f.batches[0]
    after = f.batches[10]
    d = np.min(np.linalg.norm(after[:, None, :] - elite_candidates[None, :, :], axis=2), axis=1)
    assert np.sum(d < 1e-3) >= 54


def test_no_restart_while_improving():
    class Sphere(Rastrigin):
        def evaluate(self, X):
            return np.sum((X - self.shift) ** 2, axis=1)

    res = run(Sphere(6), seed=1)
    assert res.history["restarts"] == []


def test_learning_switches_can_be_turned_off():
    f = Rastrigin(6)
    fixed = run(f, seed=2, max_iterations=20, adapt_parameters=False, learn_topology=False)
    h = fixed.history
    assert set(h["topology_reason"][1:].ravel()) <= {"initial", "kept", "diversity", "stagnation"}
    assert not h["q_table"].any()
    # Without learning the parameters are the prior schedule, identical across subswarms.
    P = h["parameters"][1:]
    np.testing.assert_allclose(P, np.broadcast_to(P[:, :1], P.shape))
    cfg = hamt.Config()
    assert P[0, 0, 0] == pytest.approx(cfg.parameter_prior_start[0], abs=0.02)
    assert P[-1, 0, 0] == pytest.approx(cfg.parameter_prior_end[0], abs=0.02)
    learned = run(f, seed=2, max_iterations=20).history
    assert learned["q_table"].any()
    assert np.ptp(learned["parameters"][1:, :, 0], axis=1).max() > 0


def test_uneven_subswarms():
    res = run(Rastrigin(3), n_subswarms=3, population_size=50, max_iterations=8)
    assert res.history["topology"].shape == (8, 3)
    assert list(res.history["topology"][0]) == ["ring", "star", "full"]
    assert res.nfev == 400


def test_actor_critic_climbs_a_bandit():
    # Reward grows with the first action component; the actor's mean must follow.
    ac = sc.ActorCritic(1, low=np.zeros(2), high=np.ones(2), prior_start=[0.3, 0.5], prior_end=[0.3, 0.5],
                        actor_lr=0.2, critic_lr=0.2, exploration_std=0.1)
    rng = np.random.default_rng(0)
    s = np.zeros((8, 1))
    before = ac.mean_action(s)[0].copy()
    for _ in range(300):
        raw, params = ac.act(s, rng)
        ac.learn(s, raw, params[:, 0], s, terminal=True)
    after = ac.mean_action(s)[0]
    assert after[0] > before[0] + 0.3
    assert abs(after[1] - before[1]) < 0.2        # the irrelevant action drifts little
    assert ac.value(s)[0] == pytest.approx(np.clip(after[0], 0, 1), abs=0.15)


def test_actor_prior_schedule():
    ac = sc.ActorCritic(4, low=np.zeros(1), high=np.full(1, 2.0), prior_start=[0.9], prior_end=[0.1])
    states = np.array([[0.0, 0.5, 0.5, 0.0], [1.0, 0.5, 0.5, 0.0]])
    np.testing.assert_allclose(ac.to_parameters(ac.mean_action(states))[:, 0], [1.8, 0.2])


def test_q_learner_finds_best_topology():
    q = sc.TopologyQLearner(n_states=2, n_actions=5, learning_rate=0.3, discount=0.0, epsilon=0.2)
    rng = np.random.default_rng(1)
    reward_of = np.array([0.1, 0.2, 0.9, 0.0, 0.3])
    for _ in range(200):
        states = rng.integers(0, 2, size=5)
        actions = q.select(states, rng)
        q.update(states, actions, reward_of[actions], states)
    greedy = sc.TopologyQLearner(2, 5, epsilon=0.0)
    greedy.Q = q.Q
    assert np.all(greedy.select(np.array([0, 1]), rng) == 2)


def test_topology_state_index_covers_all_bins():
    theta = 0.2
    t = np.repeat([0.0, 0.5, 1.0], 12)
    div = np.tile(np.repeat([0.01, 0.07, 0.15, 0.3], 3), 3)
    stall = np.tile([0, 2, 5], 12)
    idx = sc.topology_state_index(t, div, stall, theta)
    assert sorted(idx) == list(range(sc.N_TOPOLOGY_STATES))


def test_path_cost_small_map_collision_free_and_deterministic():
    from quad_planner.cost import PathCost
    from quad_planner.problem import load_map

    f = PathCost(load_map("small"))
    a = hamt.minimize(f, hamt.Config(), np.random.default_rng(21))
    b = hamt.minimize(f, hamt.Config(), np.random.default_rng(21))
    np.testing.assert_array_equal(a.x, b.x)
    terms = f.terms(f.decode(a.x)[None])
    assert terms.feasible[0] and terms.min_clearance[0] > 0.0
    assert a.cost < 1.5      # length within 50 % of the straight line


def test_plan_through_registry_gives_collision_free_smoothed_path():
    from quad_planner.planning import plan
    from quad_planner.problem import ErrorCode, load_map

    result = plan(load_map("small"), "hamt_aisl_pso", seed=4)
    assert result.success and result.error_code == ErrorCode.SUCCESS
    assert result.min_clearance > 0.0 and result.path.shape == (200, 3)
    assert result.nfev == 180 * 50 and result.attempts == 1
    assert "topology" in result.history
