"""Best-of-N for every N = 1..K, exactly from the K samples of each query.

A query with f free samples out of K: drawing N of the K without replacement, the probability
that at least one is free is

    P_q(N) = 1 - C(K - f, N) / C(K, N) = 1 - prod_{i=0}^{N-1} (K - f - i) / (K - i)

(zero terms once N > K - f: then every draw holds a free sample). ``best_of_n`` is 100 times
the mean of P_q(N) over queries: the expected best-of-N of a random subset of N of the stored
samples, with no subsampling noise. N = 1 is the free rate, N = K the stored best-of-K.

Per environment, the sums of P_q(N) over its queries and its query count feed the bootstrap
over environments (bootstrap.bootstrap_rates) exactly as the free counts do.
"""
from __future__ import annotations

import numpy as np


def _free_matrix(free) -> np.ndarray:
    f = np.asarray(free)
    if f.dtype != bool:
        raise ValueError(f"free must be a bool array, got dtype {f.dtype}")
    if f.ndim != 2 or f.size == 0:
        raise ValueError(f"free must be (Q, K) with Q, K > 0, got shape {f.shape}")
    return f


def query_best_of_n(free) -> np.ndarray:
    """free (Q, K) bool -> (Q, K) probabilities P_q(N), column N-1 for N = 1..K."""
    f = _free_matrix(free)
    K = f.shape[1]
    n_free = f.sum(1)[:, None].astype(np.float64)                  # (Q, 1)
    i = np.arange(K, dtype=np.float64)[None, :]                    # (1, K): i = 0..K-1
    # each factor (K - f - i) / (K - i) of C(K - f, N) / C(K, N); clipped at 0 once N > K - f
    factors = np.clip((K - n_free - i) / (K - i), 0.0, None)
    all_fail = np.cumprod(factors, axis=1)
    return 1.0 - all_fail


def best_of_n(free) -> np.ndarray:
    """(K,) percent: best-of-N for N = 1..K, averaged over queries."""
    return 100.0 * query_best_of_n(free).mean(0)


def best_of_n_record(free) -> dict:
    """What metrics.json stores: {"n": [1..K], "percent": [...]}."""
    curve = best_of_n(free)
    return {"n": list(range(1, curve.size + 1)), "percent": [float(v) for v in curve]}


def per_env_best_of_n(d) -> tuple[np.ndarray, np.ndarray]:
    """(num (K, E), den (E,)): per environment the summed P_q(N) for each N, and its query count."""
    p = query_best_of_n(np.asarray(d["free"], bool))               # (Q, K)
    qe = np.asarray(d["query_env"])
    E = len(d["env_index"])
    num = np.stack([np.bincount(qe, weights=p[:, n], minlength=E) for n in range(p.shape[1])])
    return num, np.bincount(qe, minlength=E).astype(np.float64)
