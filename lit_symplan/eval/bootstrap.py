"""Uncertainty: the paired bootstrap over environments and the across-seed standard error.

Paired bootstrap (Sec. 4.2). Two results A, B on the same problems; per environment e the free
counts a_e, b_e out of n_e samples. One replicate draws E environments with replacement,
idx ~ U{0..E-1}^E, and recomputes on that resample

    Delta* = 100 * (sum_idx a_e / sum_idx n_e  -  sum_idx b_e / sum_idx n_e).

Reported: the observed difference, the 2.5/97.5 percentiles of Delta* (95% interval) and its
standard error std(Delta*). Beside it, the unpaired SE sqrt(SE_A^2 + SE_B^2), each rate
resampled alone (independent draws), which ignores that both rates track the same clutter
(the paper: -1.02 [-3.06, +0.90], SE 1.01 against 2.2 unpaired).

With one environment (the fitting ladder's first rung) there is nothing to resample over
environments; ``unit="query"`` resamples the queries instead (the same pairing, each query's
free count out of its K samples), which is the right unit when the question is how well one
scene is fitted.

Across seeds: runs of one configuration give mean +/- SE with SE = std(ddof=1) / sqrt(n);
seed-matched pairs give the same statistics of the per-seed differences.
"""
from __future__ import annotations

import numpy as np

from .metrics import per_env_best, per_env_counts

N_BOOT = 10_000


UNITS = ("environment", "query")


def _query_stats(d, metric: str):
    free = np.asarray(d["free"], bool)
    if metric == "free":
        return free.sum(1).astype(np.float64), np.full(free.shape[0], float(free.shape[1]))
    if metric == "best_of_k":
        return free.any(1).astype(np.float64), np.ones(free.shape[0])
    raise ValueError(f"metric must be 'free' or 'best_of_k', got {metric!r}")


def _env_stats(d, metric: str, unit: str = "environment"):
    if unit not in UNITS:
        raise ValueError(f"bootstrap unit must be one of {UNITS}, got {unit!r}")
    if unit == "query":
        return _query_stats(d, metric)
    if metric == "free":
        _, num, den = per_env_counts(d)
    elif metric == "best_of_k":
        num, den = per_env_best(d)
    else:
        raise ValueError(f"metric must be 'free' or 'best_of_k', got {metric!r}")
    return num, den


def same_problems(a, b, atol: float = 1e-9) -> None:
    """Raise ValueError unless a and b hold the identical problems (state space, envs, starts,
    goals)."""
    sa, sb = (str(np.asarray(d.get("state_space", "r3"))) for d in (a, b))
    if sa != sb:
        raise ValueError(f"results plan in different state spaces ({sa} vs {sb}): not the same problems")
    if not np.array_equal(np.asarray(a["env_index"]), np.asarray(b["env_index"])):
        raise ValueError("results are on different environments: env_index differs "
                         f"({len(a['env_index'])} vs {len(b['env_index'])} environments)")
    for k in ("query_env", "start", "goal"):
        if np.shape(a[k]) != np.shape(b[k]) or not np.allclose(a[k], b[k], atol=atol, rtol=0):
            raise ValueError(f"results are not on the same problems: {k!r} differs")


def bootstrap_rates(num, den, n_boot: int = N_BOOT, seed: int = 0, idx=None) -> np.ndarray:
    """Per-environment counts (E,) -> (n_boot,) resampled rates in percent."""
    num, den = np.asarray(num, np.float64), np.asarray(den, np.float64)
    if num.shape != den.shape or num.ndim != 1 or num.size == 0:
        raise ValueError(f"num and den must be equal non-empty (E,) arrays, got {num.shape}, {den.shape}")
    if idx is None:
        idx = np.random.default_rng(seed).integers(0, num.size, size=(n_boot, num.size))
    return 100.0 * num[idx].sum(1) / den[idx].sum(1)


def paired_bootstrap_counts(a_num, b_num, den, n_boot: int = N_BOOT, seed: int = 0) -> dict:
    """Paired bootstrap of the rate difference A - B from per-environment counts over one den."""
    a_num, b_num = np.asarray(a_num, np.float64), np.asarray(b_num, np.float64)
    den = np.asarray(den, np.float64)
    if not (a_num.shape == b_num.shape == den.shape) or a_num.ndim != 1:
        raise ValueError(f"counts must be matching (E,) arrays, got {a_num.shape}, {b_num.shape}, "
                         f"{den.shape}")
    if n_boot < 2:
        raise ValueError(f"n_boot must be >= 2, got {n_boot}")
    E = a_num.size
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, E, size=(n_boot, E))
    diff = bootstrap_rates(a_num, den, idx=idx) - bootstrap_rates(b_num, den, idx=idx)
    ra = bootstrap_rates(a_num, den, idx=rng.integers(0, E, size=(n_boot, E)))
    rb = bootstrap_rates(b_num, den, idx=rng.integers(0, E, size=(n_boot, E)))
    se_a, se_b = float(ra.std(ddof=1)), float(rb.std(ddof=1))
    rate_a = 100.0 * a_num.sum() / den.sum()
    rate_b = 100.0 * b_num.sum() / den.sum()
    lo, hi = np.percentile(diff, [2.5, 97.5])
    return {"rate_a": float(rate_a), "rate_b": float(rate_b), "diff": float(rate_a - rate_b),
            "boot_mean": float(diff.mean()), "ci95": [float(lo), float(hi)],
            "se": float(diff.std(ddof=1)), "se_a": se_a, "se_b": se_b,
            "se_unpaired": float(np.hypot(se_a, se_b)), "environments": int(E), "n_boot": int(n_boot),
            "seed": int(seed)}


def paired_bootstrap(a, b, metric: str = "free", n_boot: int = N_BOOT, seed: int = 0,
                     unit: str = "environment") -> dict:
    """Paired bootstrap over environments (or ``unit="query"``: over queries) between two
    results mappings on the same problems."""
    same_problems(a, b)
    a_num, a_den = _env_stats(a, metric, unit)
    b_num, b_den = _env_stats(b, metric, unit)
    if metric == "free" and not np.array_equal(a_den, b_den):
        # Different K per query (e.g. a classical planner's 1 run vs a learned 20 samples):
        # compare rates per environment on a common denominator by rescaling counts.
        b_num = b_num * a_den / np.where(b_den > 0, b_den, 1)
    out = paired_bootstrap_counts(a_num, b_num, a_den, n_boot=n_boot, seed=seed)
    out["metric"] = metric
    out["unit"] = unit
    out["a"] = str(a.get("planner_name", ""))
    out["b"] = str(b.get("planner_name", ""))
    return out


def across_seeds(values) -> dict:
    """Runs of one config -> {mean, se, std, n, values}; se = std(ddof=1)/sqrt(n) (0 when n = 1)."""
    v = np.asarray(values, np.float64).ravel()
    if v.size == 0:
        raise ValueError("across_seeds needs at least one value")
    std = float(v.std(ddof=1)) if v.size > 1 else 0.0
    return {"mean": float(v.mean()), "se": std / np.sqrt(v.size), "std": std, "n": int(v.size),
            "values": v.tolist()}


def seed_matched(a_values, b_values) -> dict:
    """Per-seed differences a_i - b_i -> across_seeds of them (the paper's seed-matched gaps)."""
    a, b = np.asarray(a_values, np.float64).ravel(), np.asarray(b_values, np.float64).ravel()
    if a.shape != b.shape:
        raise ValueError(f"seed-matched comparison needs the same number of runs, got {a.size} and {b.size}")
    return across_seeds(a - b)
