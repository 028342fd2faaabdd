"""The compiled swarm bookkeeping against the numpy formulations it replaced.

Each reference below is the plain numpy code the optimisers used before their
bookkeeping was compiled; with the same inputs and the same random stream the
compiled versions must give the same numbers, bit for bit (that is what keeps
seeded plans the same as before).  The full-run comparison with the previous
planner over 100 seeds is ``bench/bench_planner.py --equivalence``.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from quad_planner.optimizers import swarm_common as sc
from quad_planner.reductions import median, pairwise_sum, segment_sum


# ----------------------------------------------------------------- reductions
def test_pairwise_sum_is_numpys_add_reduce():
    rng = np.random.default_rng(3)
    for n in [*range(0, 2100), 4097, 100_003]:
        x = rng.standard_normal(n) * 10.0 ** rng.uniform(-6, 6, n)
        assert pairwise_sum(x, n) == np.add.reduce(x), n


def test_segment_sum_is_numpys_reduceat():
    rng = np.random.default_rng(4)
    for _ in range(300):
        n, dim = int(rng.integers(1, 80)), int(rng.integers(1, 40))
        Z = rng.standard_normal((n, dim)) * 10.0 ** rng.uniform(-4, 4, (n, dim))
        offsets = np.unique(np.concatenate([[0], rng.integers(0, n, int(rng.integers(0, 6)))]))
        ends = np.append(offsets[1:], n)
        rows = np.add.reduceat(Z, offsets, axis=0)
        flat = np.add.reduceat(Z[:, 0], offsets)
        for g, (lo, hi) in enumerate(zip(offsets, ends)):
            assert segment_sum(Z[:, 0].copy(), lo, hi - lo) == flat[g]
            for d in range(dim):
                assert segment_sum(np.ascontiguousarray(Z[lo:hi, d]), 0, hi - lo) == rows[g, d]


def test_median_is_numpys():
    rng = np.random.default_rng(5)
    for n in range(1, 60):
        x = rng.standard_normal(n) * 10.0 ** rng.uniform(-3, 3, n)
        assert median(x) == np.median(x)


# ----------------------------------------------------------------- references
def reference_group_diversity(X, lower, upper, offsets):
    sizes = np.diff(np.append(offsets, X.shape[0]))
    Z = (X - lower) / (upper - lower)
    centroid = np.add.reduceat(Z, offsets, axis=0) / sizes[:, None]
    group = np.repeat(np.arange(offsets.shape[0]), sizes)
    d = np.sqrt(np.sum((Z - centroid[group]) ** 2, axis=1))
    out = np.add.reduceat(d, offsets) / sizes / np.sqrt(X.shape[1])
    return np.where(sizes > 1, out, 0.0)


def reference_exemplars(pbest_cost, learn_prob, dim, rng, rows=None):
    n = pbest_cost.shape[0]
    rows = np.arange(n) if rows is None else np.asarray(rows, dtype=int)
    m = rows.shape[0]
    own = np.repeat(rows[:, None], dim, axis=1)
    if n < 3 or m == 0:
        return own
    a = rng.integers(0, n - 1, size=(m, dim))
    b = rng.integers(0, n - 1, size=(m, dim))
    a += a >= own
    b += b >= own
    winner = np.where(pbest_cost[a] <= pbest_cost[b], a, b)
    learn = rng.random((m, dim)) < np.asarray(learn_prob)[rows][:, None]
    forced = rng.integers(0, dim, size=m)
    nobody = ~learn.any(axis=1)
    learn[nobody, forced[nobody]] = True
    return np.where(learn, winner, own)


def reference_levy(rng, shape, exponent=1.5, max_abs=20.0):
    b = float(exponent)
    sigma = (math.gamma(1 + b) * math.sin(math.pi * b / 2)
             / (math.gamma((1 + b) / 2) * b * 2 ** ((b - 1) / 2))) ** (1 / b)
    u = rng.normal(0.0, sigma, size=shape)
    v = np.abs(rng.normal(0.0, 1.0, size=shape))
    return np.clip(u / np.maximum(v, 1e-12) ** (1 / b), -max_abs, max_abs)


class ReferenceBanks(sc.MemoryBanks):
    """MemoryBanks.update as numpy code (np.unique, the full distance matrix)."""

    def update(self, X, cost, improved_global=None):
        top = np.argsort(cost, kind="stable")[:2 * self.size]  # the candidates: the best, ties by index
        cand_x = np.concatenate([self.elite_x, X[top]])
        cand_c = np.concatenate([self.elite_cost, cost[top]])
        order = np.argsort(cand_c, kind="stable")
        _, first = np.unique(cand_x[order], axis=0, return_index=True)
        keep = order[np.sort(first)[: self.size]]
        self.elite_x, self.elite_cost = cand_x[keep], cand_c[keep]
        pool_x = np.concatenate([self.diverse_x, self.elite_x, X[top]])
        pool_c = np.concatenate([self.diverse_cost, self.elite_cost, cost[top]])
        good = pool_c <= np.median(pool_c)
        pool_x, pool_c = pool_x[good], pool_c[good]
        Zp = pool_x / self.span
        dist = np.sqrt(np.sum((Zp[:, None, :] - Zp[None, :, :]) ** 2, axis=2))
        chosen = [int(np.argmin(pool_c))]
        dmin = dist[chosen[0]].copy()
        while len(chosen) < min(self.size, pool_x.shape[0]):
            j = int(np.argmax(dmin))
            if dmin[j] <= 1e-12:
                break
            chosen.append(j)
            np.minimum(dmin, dist[j], out=dmin)
        self.diverse_x, self.diverse_cost = pool_x[chosen], pool_c[chosen]
        if improved_global is not None:
            self.recent_x = np.concatenate([self.recent_x, np.asarray(improved_global, float)[None, :]])[-self.size:]


# ----------------------------------------------------------------- comparisons
def test_group_diversity_is_the_numpy_formula():
    rng = np.random.default_rng(6)
    lower, upper = -np.arange(1.0, 8.0), np.arange(2.0, 9.0)
    for n, offsets in ((180, [0, 36, 72, 108, 144]), (11, [0, 4, 9, 10]), (5, [0])):
        X = lower + rng.random((n, 7)) * (upper - lower)
        X[:3] = X[3]  # identical particles
        assert np.array_equal(sc.group_diversity(X, lower, upper, np.array(offsets)),
                              reference_group_diversity(X, lower, upper, np.array(offsets)))


@pytest.mark.parametrize("seed", range(5))
def test_memory_banks_hold_the_numpy_formulations_rows(seed):
    rng = np.random.default_rng(seed)
    lower, upper = np.zeros(6), np.array([1.0, 2.0, 3.0, 1.0, 2.0, 3.0])
    fast, ref = sc.MemoryBanks(lower, upper, size=10), ReferenceBanks(lower, upper, size=10)
    for it in range(25):
        X = lower + rng.random((40, 6)) * (upper - lower)
        X[5:9] = X[4]  # duplicates must not crowd the banks
        X[10] = fast.elite_x[0] if fast.elite_x.size else X[10]
        cost = np.round(rng.random(40), 2) + 0.1 * (it == 0)  # ties
        best = X[int(np.argmin(cost))] if it % 3 == 0 else None
        fast.update(X, cost, best)
        ref.update(X, cost, best)
        for name in ("elite_x", "elite_cost", "diverse_x", "diverse_cost", "recent_x"):
            assert np.array_equal(getattr(fast, name), getattr(ref, name)), (it, name)


@pytest.mark.parametrize("topologies", [(0, 1, 2, 3, 4), (3, 3, 3, 3, 3), (4, 0, 3, 1, 2)])
def test_neighbourhood_bests_equal_informant_best_per_subswarm(topologies):
    cost = np.round(np.random.default_rng(7).random(61), 1)  # many ties
    offsets = np.array([0, 13, 25, 37, 50])
    ends = np.append(offsets[1:], cost.size)
    draws = np.random.default_rng(8).random((61, 3))
    got = sc.neighbourhood_bests(np.array(topologies), cost, offsets, draws)
    for t, lo, hi in zip(topologies, offsets, ends):
        if sc.TOPOLOGIES[t] == "dynamic":
            # itself and three informants floor(u * size), the lowest cost, the first of equals
            cand = np.concatenate([np.arange(hi - lo)[:, None], (draws[lo:hi] * (hi - lo)).astype(int)], axis=1)
            want = cand[np.arange(hi - lo), np.argmin(cost[lo:hi][cand], axis=1)] + lo
        else:
            want = sc.informant_best(sc.TOPOLOGIES[t], cost[lo:hi], np.random.default_rng(0)) + lo
        assert np.array_equal(got[lo:hi], want), sc.TOPOLOGIES[t]


def test_comprehensive_exemplars_are_the_numpy_formulation():
    for seed in range(5):
        cost = np.round(np.random.default_rng(seed).random(36), 1)
        prob = sc.clpso_learning_probabilities(36)
        for rows in (None, np.array([0, 5, 35]), np.array([], dtype=int)):
            a, b = np.random.default_rng(seed), np.random.default_rng(seed)
            assert np.array_equal(sc.comprehensive_exemplars(cost, prob, 30, a, rows=rows),
                                  reference_exemplars(cost, prob, 30, b, rows=rows))
            assert a.random() == b.random()


def test_levy_steps_are_the_two_normal_draws():
    for shape in ((7, 30), (0, 30), 5):
        a, b = np.random.default_rng(9), np.random.default_rng(9)
        assert np.array_equal(sc.levy_steps(a, shape), reference_levy(b, shape))
        assert a.random() == b.random()


def test_strategy_reselect_draws_as_rng_choice():
    for seed in range(5):
        learner = sc.StrategyLearner(5, window=3)
        rng = np.random.default_rng(seed)
        for _ in range(6):
            learner.record(rng.integers(0, 5, 50), rng.random(50) < 0.4)
        current, improved = rng.integers(0, 5, 50), rng.random(50) < 0.3
        eligible = rng.random(50) < 0.8
        a, b = np.random.default_rng(seed + 10), np.random.default_rng(seed + 10)
        got = learner.reselect(current, improved, a, 0.5, eligible)
        redraw = ~improved & (b.random(50) < 0.5) & eligible
        want = np.where(redraw, b.choice(5, size=50, p=learner.probabilities), current)
        assert np.array_equal(got, want)
        assert a.random() == b.random()


def test_strategy_probabilities_over_the_window():
    learner = sc.StrategyLearner(3, window=2, min_probability=0.05)
    history = [(np.array([0, 0, 1, 2]), np.array([True, False, True, False])),
               (np.array([1, 1, 1, 2]), np.array([False, False, True, True])),
               (np.array([2, 2, 0, 0]), np.array([True, True, True, False]))]
    for strategy, improved in history:
        learner.record(strategy, improved)
    uses = sum(np.bincount(s, minlength=3) for s, _ in history[1:])
    succ = sum(np.bincount(s[i], minlength=3) for s, i in history[1:])
    rate = (succ + 1.0) / (uses + 2.0)
    assert np.array_equal(learner.probabilities, 0.05 + (1.0 - 0.05 * 3) * (rate / rate.sum()))


def test_q_learner_select_and_update_are_the_numpy_formulation():
    q = sc.TopologyQLearner(36, 5, epsilon=0.3)
    q.Q[:] = np.round(np.random.default_rng(1).random(q.Q.shape), 1)
    states = np.array([3, 3, 17, 35, 0])
    u = np.random.default_rng(2).random((5, q.draws_per_state))
    got = q.select_from_uniforms(states, u.reshape(-1))
    qs = q.Q[states]
    greedy = np.argmax(qs + u[:, :5] * 1e-9 * (qs == qs.max(axis=1, keepdims=True)), axis=1)
    explore = u[:, 5] < 0.3
    assert np.array_equal(got, np.where(explore, (u[:, 6] * 5).astype(int), greedy))
    assert explore.any() and not explore.all()
    assert np.array_equal(q.select(states, np.random.default_rng(2)), got)  # select() draws those uniforms
    ref = q.Q.copy()
    rewards, nxt = np.array([1.0, 0.5, 0.0, 2.0, 1.5]), np.array([3, 4, 17, 35, 1])
    for s, act, r, s2 in zip(states, got, rewards, nxt):
        ref[s, act] += q.learning_rate * (r + q.discount * ref[s2].max() - ref[s, act])
    q.update(states, got, rewards, nxt)
    assert np.array_equal(q.Q, ref)


def test_topology_state_index_is_the_numpy_formula():
    theta = 0.12
    t = np.linspace(0.0, 1.0, 23)
    div = np.linspace(0.0, 0.3, 23)
    div[::4] = [theta / 4, theta / 2, theta, 0.0, theta, theta / 2]
    stall = np.arange(23) % 5
    want = (np.minimum((t * 3).astype(int), 2) * 12 + np.digitize(div, [theta / 4, theta / 2, theta]) * 3
            + np.where(stall <= 0, 0, np.where(stall <= 2, 1, 2)))
    assert np.array_equal(sc.topology_state_index(t, div, stall, theta), want)
    assert sc.topology_state_index(0.5, 0.2, 3, theta) == want[0] * 0 + 12 + 9 + 2


_OPTIMISERS_COMPILED_VS_INTERPRETED = r'''
import sys
import numpy as np
from quad_planner.cost import PathCost
from quad_planner.optimizers import OPTIMIZERS
from quad_planner.problem import load_map
cost = PathCost(load_map("small"))
rows = []
for name in ("hamt_aisl_pso", "aisl_pso", "damt_pso"):
    minimize, Config = OPTIMIZERS[name]
    res = minimize(cost, Config(max_iterations=12, population_size=30), np.random.default_rng(4))
    rows.append(np.concatenate([res.x, [res.cost], res.convergence]))
np.save(sys.argv[1], np.array(rows))
'''


def test_compiled_bookkeeping_is_bit_identical_to_the_interpreted_one(tmp_path):
    """NUMBA_DISABLE_JIT=1 runs the kernels as the Python they are written in: same runs, same bits."""
    from quad_sim.testing import compiled_and_interpreted

    compiled, interpreted = compiled_and_interpreted(_OPTIMISERS_COMPILED_VS_INTERPRETED, tmp_path)
    assert compiled.shape[0] == 3 and np.all(np.isfinite(compiled))
    assert np.array_equal(compiled, interpreted)
