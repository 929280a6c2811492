"""The paired bootstrap against a direct computation: files with different sample counts (B's
samples partly free), and the 95% interval as the 2.5/97.5 percentiles of resampled differences.

The direct computation draws its own environments (another generator), so the comparison holds
for any order of draws inside ``paired_bootstrap``; its tolerances are a small fraction of the
bootstrap's spread, far below the gap a wrong percentile or a missing rescaling opens.
"""
import numpy as np
import pytest

from lit_symplan.eval.bootstrap import paired_bootstrap

E, N_BOOT = 40, 20_000


def _results(free, query_env):
    Q = free.shape[0]
    return {"env_index": np.arange(E), "query_env": query_env, "start": np.zeros((Q, 3)),
            "goal": np.ones((Q, 3)), "free": free}


@pytest.fixture(scope="module")
def pair():
    """A: 8 samples per query, B: 3 (partly free); unequal queries per environment; shared
    per-environment difficulty (the pairing)."""
    rng = np.random.default_rng(0)
    query_env = np.repeat(np.arange(E), rng.integers(2, 7, E))
    p = rng.uniform(0.1, 0.9, E)[query_env]
    a = rng.random((query_env.size, 8)) < np.clip(p + 0.1, 0, 1)[:, None]
    b = rng.random((query_env.size, 3)) < p[:, None]
    assert 0 < b.mean() < 1
    return _results(a, query_env), _results(b, query_env)


def _direct(a, b, seed=123):
    """Per-resample rate difference computed from the definition: each file's free samples over
    its own samples on the same resampled environments."""
    def counts(d):
        f = d["free"]
        return (np.bincount(d["query_env"], f.sum(1), E),
                np.bincount(d["query_env"], minlength=E) * f.shape[1])
    (na, da), (nb, db) = counts(a), counts(b)
    idx = np.random.default_rng(seed).integers(0, E, (N_BOOT, E))
    boot = 100 * (na[idx].sum(1) / da[idx].sum(1) - nb[idx].sum(1) / db[idx].sum(1))
    return 100 * (na.sum() / da.sum() - nb.sum() / db.sum()), 100 * nb.sum() / db.sum(), boot


def test_different_sample_counts_are_rescaled(pair):
    a, b = pair
    diff, rate_b, boot = _direct(a, b)
    r = paired_bootstrap(a, b, n_boot=N_BOOT, seed=0)
    assert r["diff"] == pytest.approx(diff, abs=1e-9)
    assert r["rate_b"] == pytest.approx(rate_b, abs=1e-9)
    assert r["se"] == pytest.approx(boot.std(ddof=1), rel=0.05)
    # the missing rescaling would divide B's 3-sample counts by A's 8-sample denominators
    nb = b["free"].sum()
    assert abs(100 * nb / a["free"].size - rate_b) > 10


def test_interval_is_the_95_percent_percentiles(pair):
    a, b = pair
    _, _, boot = _direct(a, b)
    r = paired_bootstrap(a, b, n_boot=N_BOOT, seed=0)
    want = np.percentile(boot, [2.5, 97.5])
    tol = 0.05 * boot.std()
    assert r["ci95"] == pytest.approx(want.tolist(), abs=tol)
    # negative control: a 90% interval lies outside that tolerance at both ends
    ninety = np.percentile(boot, [5, 95])
    assert np.all(np.abs(ninety - want) > 4 * tol)
