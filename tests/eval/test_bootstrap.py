"""The paired bootstrap recovers a planted difference and its standard error."""
import numpy as np
import pytest

from lit_symplan.eval.bootstrap import (
    across_seeds,
    paired_bootstrap,
    paired_bootstrap_counts,
    same_problems,
    seed_matched,
)


def _synthetic(rng, E=50, n=200, delta=0.05):
    """Per-env difficulty p_e shared by A and B (the pairing); A is delta better everywhere."""
    p = rng.uniform(0.05, 0.8, E)
    a = rng.binomial(n, np.clip(p + delta, 0, 1))
    b = rng.binomial(n, p)
    return a, b, np.full(E, float(n)), p


def test_recovers_known_difference_and_se():
    rng = np.random.default_rng(0)
    # the sampling distribution of the observed difference, by simulating fresh data sets
    diffs = []
    for _ in range(400):
        a, b, n, _ = _synthetic(rng)
        diffs.append(100 * (a.sum() - b.sum()) / n.sum())
    true_se = np.std(diffs, ddof=1)
    assert np.mean(diffs) == pytest.approx(5.0, abs=0.3)
    a, b, n, _ = _synthetic(np.random.default_rng(1))
    r = paired_bootstrap_counts(a, b, n, n_boot=4000, seed=0)
    assert r["ci95"][0] < 5.0 < r["ci95"][1]
    assert r["se"] == pytest.approx(true_se, rel=0.3)
    # clutter is shared, so pairing must beat the unpaired SE by a wide margin
    assert r["se_unpaired"] > 2.5 * r["se"]


def test_negative_control_no_difference():
    rng = np.random.default_rng(2)
    p = rng.uniform(0.05, 0.8, 50)
    a, b = rng.binomial(200, p), rng.binomial(200, p)
    r = paired_bootstrap_counts(a, b, np.full(50, 200.0), n_boot=4000, seed=0)
    assert r["ci95"][0] < 0 < r["ci95"][1]


def test_seeded_and_identical_inputs():
    a, b, n, _ = _synthetic(np.random.default_rng(3))
    r1 = paired_bootstrap_counts(a, b, n, n_boot=500, seed=7)
    r2 = paired_bootstrap_counts(a, b, n, n_boot=500, seed=7)
    assert r1 == r2
    z = paired_bootstrap_counts(a, a, n, n_boot=500, seed=7)
    assert z["diff"] == 0 and z["se"] == 0


def _res(free, env_index=(0, 1), start=None):
    Q = free.shape[0]
    return {"env_index": np.array(env_index), "query_env": np.arange(Q) % len(env_index),
            "start": np.zeros((Q, 3)) if start is None else start, "goal": np.ones((Q, 3)), "free": free}


def test_results_level_and_problem_check():
    fa = np.array([[1, 1], [0, 1], [1, 0], [0, 0]], bool)
    fb = np.zeros((4, 2), bool)
    r = paired_bootstrap(_res(fa), _res(fb), n_boot=200)
    assert r["diff"] == pytest.approx(50.0)
    rk = paired_bootstrap(_res(fa), _res(fb[:, :1]), n_boot=200)     # K differs: rates still paired
    assert rk["diff"] == pytest.approx(50.0)
    rb = paired_bootstrap(_res(fa), _res(fb), metric="best_of_k", n_boot=200)
    assert rb["diff"] == pytest.approx(75.0)
    with pytest.raises(ValueError, match="start"):
        same_problems(_res(fa), _res(fb, start=np.ones((4, 3))))
    with pytest.raises(ValueError, match="env_index"):
        same_problems(_res(fa), _res(fb, env_index=(0, 2)))
    with pytest.raises(ValueError, match="metric"):
        paired_bootstrap(_res(fa), _res(fb), metric="nope")


def test_across_seeds():
    s = across_seeds([14.4, 14.6, 14.8])
    assert s["mean"] == pytest.approx(14.6) and s["se"] == pytest.approx(0.2 / np.sqrt(3))
    m = seed_matched([15.5, 15.7], [14.5, 14.6])
    assert m["mean"] == pytest.approx(1.05)
    with pytest.raises(ValueError, match="same number"):
        seed_matched([1, 2], [1])


def _one_env_results(free):
    """A results-like mapping on one environment: free (Q, K), the same problems for any free."""
    Q = free.shape[0]
    return {"free": free, "env_index": np.array([0]), "query_env": np.zeros(Q, int),
            "start": np.zeros((Q, 3)), "goal": np.ones((Q, 3))}


def test_query_unit_resamples_queries_where_one_environment_has_no_spread():
    """One environment: the environment bootstrap is a point, the query bootstrap an interval
    that covers the planted difference; identical results give exactly zero either way."""
    rng = np.random.default_rng(5)
    p = rng.uniform(0.1, 0.7, 100)                                     # per-query difficulty, shared
    a = _one_env_results(rng.random((100, 20)) < np.clip(p + 0.15, 0, 1)[:, None])
    b = _one_env_results(rng.random((100, 20)) < p[:, None])
    env = paired_bootstrap(a, b, n_boot=2000)
    assert env["ci95"][0] == env["ci95"][1] == pytest.approx(env["diff"])
    q = paired_bootstrap(a, b, n_boot=2000, unit="query")
    assert q["unit"] == "query" and q["environments"] == 100
    assert q["ci95"][0] < 15.0 < q["ci95"][1] and q["ci95"][0] > 0
    assert q["diff"] == pytest.approx(env["diff"])
    same = paired_bootstrap(a, a, n_boot=500, unit="query")
    assert same["ci95"] == [0.0, 0.0]
    best = paired_bootstrap(a, b, metric="best_of_k", n_boot=500, unit="query")
    assert best["rate_a"] == pytest.approx(100 * a["free"].any(1).mean())
    with pytest.raises(ValueError, match="unit"):
        paired_bootstrap(a, b, unit="pair")
