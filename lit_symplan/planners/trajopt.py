"""TrajOpt (Schulman et al. 2014): sequential convex optimisation with a trust region.

Variables: the N-2 interior waypoints xi (endpoints fixed). Collision samples: every waypoint
and every segment midpoint p_k = w0 x_a + w1 x_b. For each sample k and obstacle j within
d_check the signed distance d_kj = sdf_j(p_k) - rho is linearised,
    d_kj(xi) ~ d_kj(xi0) + n_kj . (p_k(xi) - p_k(xi0)),   n_kj = grad sdf_j(p_k(xi0)),
each obstacle separately (their min is not smooth). Each convex subproblem is the QP

    min  sum_i |x_{i+1} - x_i|^2 + mu sum_kj t_kj
    s.t. t_kj >= d_safe - d_kj(xi) (linearised),  t_kj >= 0,  |xi - xi0|_inf <= Delta,  xi in [-1,1]^3

solved by Clarabel, an interior-point QP solver (the hinge penalty mu |d_safe - d|^+ written with
slacks). A step is accepted
when the true merit f + mu sum |d_safe - d|^+ improves by at least ``accept_ratio`` of the
model's prediction (then Delta grows by 1.5), else Delta halves; when the model predicts no
improvement or Delta < min_trust the round ends, and if constraints are still violated, mu is
multiplied by ``mu_factor`` (Schulman et al., Alg. 1). Success = the dense check passes.
"""
from __future__ import annotations

import time

import clarabel
import numpy as np
import scipy.sparse as sp

from ..constants import N_WAYPOINTS, ROBOT_RADIUS, SPACING
from ..geometry.scene import Scene
from .base import PlanResult
from .common import SceneArrays, as_arrays, begin_plan, straight_line
from .distance_kernel import primitive_distances


def _samples(N: int):
    """Collision samples of an N-waypoint path: (a (M,), b (M,), w0 (M,), w1 (M,))."""
    wa = np.arange(1, N - 1)
    sa = np.arange(0, N - 1)
    a, b = np.concatenate([wa, sa]), np.concatenate([wa, sa + 1])
    w0 = np.concatenate([np.ones(len(wa)), np.full(len(sa), 0.5)])
    w1 = np.concatenate([np.zeros(len(wa)), np.full(len(sa), 0.5)])
    return a, b, w0, w1


class TrajOpt:
    """TrajOpt planner from the straight line. Hyper-parameters (defaults):

    d_safe 0.01 (required clearance beyond rho), d_check 0.06 (obstacles linearised within this
    clearance), mu0 10 with mu_factor 10 for at most 4 penalty rounds, at most 15 convexifications
    per round, trust region Delta0 0.1 (inf-norm box, metres), min_trust 1e-4, accept_ratio 0.1.
    """

    name = "trajopt"

    def __init__(self, d_safe: float = 0.01, d_check: float = 0.06, mu0: float = 10.0,
                 mu_factor: float = 10.0, penalty_rounds: int = 4, max_convexify: int = 15,
                 trust0: float = 0.1, min_trust: float = 1e-4, accept_ratio: float = 0.1,
                 rho: float = ROBOT_RADIUS, spacing: float = SPACING):
        if not (d_check > d_safe >= 0):
            raise ValueError(f"need d_check > d_safe >= 0, got d_safe={d_safe}, d_check={d_check}")
        if mu0 <= 0 or mu_factor <= 1:
            raise ValueError(f"need mu0 > 0 and mu_factor > 1, got {mu0}, {mu_factor}")
        if trust0 <= 0 or min_trust <= 0 or not 0 < accept_ratio < 1:
            raise ValueError(f"bad trust-region settings {trust0}, {min_trust}, {accept_ratio}")
        if penalty_rounds < 1 or max_convexify < 1:
            raise ValueError("penalty_rounds and max_convexify must be >= 1")
        self.d_safe, self.d_check, self.mu0, self.mu_factor = d_safe, d_check, mu0, mu_factor
        self.penalty_rounds, self.max_convexify = int(penalty_rounds), int(max_convexify)
        self.trust0, self.min_trust, self.accept_ratio = trust0, min_trust, accept_ratio
        self.rho, self.spacing = rho, spacing

    # ---- the exact and the linearised merit ------------------------------------------------
    def _distances(self, X, arr: SceneArrays, smp):
        a, b, w0, w1 = smp
        pts = w0[:, None] * X[a] + w1[:, None] * X[b]
        D, G = primitive_distances(np.ascontiguousarray(pts), *arr.full)
        return D - self.rho, G                                    # (M, J), (M, J, 3)

    @staticmethod
    def length_cost(X) -> float:
        return float(np.sum(np.diff(X, axis=0) ** 2))

    def merit(self, X, arr, smp, mu) -> float:
        d, _ = self._distances(X, arr, smp)
        return self.length_cost(X) + mu * float(np.maximum(self.d_safe - d, 0.0).sum())

    def convexify(self, X, arr, smp):
        """The active linearised constraints at X: rows (K,), their coefficient blocks."""
        d, G = self._distances(X, arr, smp)
        k, j = np.nonzero(d < self.d_check)
        return k, d[k, j], G[k, j]                                # (K,), (K,), (K, 3)

    def solve_qp(self, X0, lin, smp, mu, trust):
        """One convex subproblem (Clarabel) -> (X_new, model merit at X_new) or None if it failed."""
        N = X0.shape[0]
        n = N - 2
        nv = 3 * n
        k, d0, g = lin
        K = len(k)
        a, b, w0, w1 = smp
        # length cost sum |x_{i+1} - x_i|^2 = xi^T (A (x) I3) xi - 2 c^T xi + const
        A = sp.diags([-np.ones(n - 1), 2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1])
        P = sp.block_diag([2 * sp.kron(A, sp.eye(3)), sp.csc_matrix((K, K))], format="csc")
        q = np.zeros(nv + K)
        q[0:3] = -2 * X0[0]
        q[nv - 3:nv] = -2 * X0[-1]
        q[nv:] = mu
        # linearised hinge rows: sum_w w n . x_var + t >= d_safe - d0 + sum_w w n . x0_var
        rows, cols, vals = [], [], []
        rhs = self.d_safe - d0
        for wts, idx in ((w0, a), (w1, b)):
            wk, ik = wts[k], idx[k]
            m = (wk != 0) & (ik >= 1) & (ik <= N - 2)
            r = np.nonzero(m)[0]
            for c in range(3):
                rows.append(r)
                cols.append(3 * (ik[m] - 1) + c)
                vals.append(wk[m] * g[m, c])
            rhs = rhs + np.where(m, wk * np.einsum("kc,kc->k", g, X0[ik]), 0.0)
        rows.append(np.arange(K))
        cols.append(nv + np.arange(K))
        vals.append(np.ones(K))
        Ac = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                           shape=(K, nv + K))
        x0 = X0[1:-1].reshape(-1)
        lo = np.maximum(x0 - trust, -1.0)
        hi = np.minimum(x0 + trust, 1.0)
        # Clarabel form A z + s = b, s >= 0:  -Ac z <= -rhs,  -t <= 0,  xi <= hi,  -xi <= -lo
        Ix = sp.hstack([sp.eye(nv), sp.csc_matrix((nv, K))])
        It = sp.hstack([sp.csc_matrix((K, nv)), sp.eye(K)])
        Aall = sp.vstack([-Ac, -It, Ix, -Ix], format="csc")
        ball = np.concatenate([-rhs, np.zeros(K), hi, -lo])
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        solver = clarabel.DefaultSolver(sp.triu(P, format="csc"), q, Aall, ball,
                                        [clarabel.NonnegativeConeT(len(ball))], settings)
        res = solver.solve()
        z = np.asarray(res.x)
        if res.status not in (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved) \
                or not np.all(np.isfinite(z)):
            return None
        z = z[:nv]
        X = X0.copy()
        X[1:-1] = z.reshape(n, 3)
        t = np.maximum(rhs - Ac[:, :nv] @ z, 0.0)                   # exact hinge of the model
        return X, self.length_cost(X) + mu * float(t.sum())

    # ---- Schulman et al., Alg. 1 ----------------------------------------------------------------
    def optimize(self, X, scene):
        """-> (X, info) after the penalty / trust-region loop from X (N, 3)."""
        arr = as_arrays(scene)
        X = np.array(X, dtype=np.float64)
        smp = _samples(X.shape[0])
        mu, trust = self.mu0, self.trust0
        qps = 0
        for rnd in range(self.penalty_rounds):
            for _ in range(self.max_convexify):
                lin = self.convexify(X, arr, smp)
                merit0 = self.merit(X, arr, smp, mu)
                stop = False
                while True:
                    out = self.solve_qp(X, lin, smp, mu, trust)
                    qps += 1
                    if out is None:
                        stop = True
                        break
                    Xn, model = out
                    model_gain = merit0 - model
                    if model_gain < 1e-7 * max(1.0, abs(merit0)):
                        stop = True
                        break
                    true_gain = merit0 - self.merit(Xn, arr, smp, mu)
                    if true_gain >= self.accept_ratio * model_gain:
                        X = Xn
                        trust = min(1.5 * trust, 1.0)
                        break
                    trust *= 0.5
                    if trust < self.min_trust:
                        stop = True
                        break
                if stop:
                    break
            d, _ = self._distances(X, arr, smp)
            far = d.size == 0 or d.min() >= self.d_safe - 1e-4           # no obstacle: nothing to be near
            if far and arr.clearance(X, self.spacing, self.rho) >= 0:
                return X, {"rounds": rnd + 1, "qps": qps, "mu": mu}
            mu *= self.mu_factor
            trust = max(trust, self.trust0)
        return X, {"rounds": self.penalty_rounds, "qps": qps, "mu": mu}

    def plan(self, scene: Scene, start, goal, rng: np.random.Generator | None = None) -> PlanResult:
        """From the straight line; deterministic (rng unused)."""
        t0, start, goal, arr, failed = begin_plan(scene, start, goal, self.rho)
        if failed:
            return failed
        X, info = self.optimize(straight_line(start, goal, N_WAYPOINTS), arr)
        X[0], X[-1] = start, goal
        clr = arr.clearance(X, self.spacing, self.rho)
        ok = clr >= 0
        info["clearance"] = clr
        return PlanResult(X, ok, "" if ok else "collides after SCO converged", time.perf_counter() - t0, info)
