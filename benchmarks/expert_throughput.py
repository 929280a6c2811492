"""Expert-pipeline throughput on the calibrated held-out scenes, against a plain numpy-callback
OMPL pipeline timed in the same run (one core: run with OMP/NUMBA/MKL threads = 1).

ours:     lit_symplan.planners.Expert.plan_many (OMPL RRT-Connect with a compiled validity
          callback and a conservative-advancement MotionValidator, explicit timed termination,
          numba shortcutting, arc-length resampling, numba CHOMP refinement, dense check).
baseline: the same four stages written the plain way: OMPL SimpleSetup with a numpy
          state-validity callback at a 0.01 motion-check resolution and ss.solve(t), numpy
          shortcutting (segments densely sampled at 0.01), the same resampling, the same CHOMP
          update vectorised in numpy (same hyper-parameters and iteration count), numpy dense check.

    OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python benchmarks/expert_throughput.py \
        --envs 250-259 --pairs 5 --paths 15
"""
from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from lit_symplan.benchmark import heldout_problems, make_scene, parse_env_range
from lit_symplan.constants import N_WAYPOINTS, ROBOT_RADIUS, SPACING
from lit_symplan.geometry import sdf as reference_sdf
from lit_symplan.planners import Expert, resample_uniform
from lit_symplan.planners.chomp import smoothness_metric_inverse
from lit_symplan.planners.common import PLAN_MARGIN, SceneArrays
from lit_symplan.planners.expert import default_refiner


# ---------------------------------------------------------------- the plain numpy baseline
class NumpySDF:
    """Vectorised numpy sdf and gradient of the nearest primitive: P (M, 3) -> (M,), (M, 3)."""

    def __init__(self, scene):
        s = scene.to_numpy()
        self.sc, self.sr = np.asarray(s.sphere_centers, float), np.asarray(s.sphere_radii, float)
        self.bc, self.bh = np.asarray(s.box_centers, float), np.asarray(s.box_half_extents, float)
        self.br = np.asarray(s.box_rotations, float)

    def __call__(self, P, grad=False):
        P = np.atleast_2d(P)
        ds = P[:, None] - self.sc[None]                                   # (M, S, 3)
        ns = np.linalg.norm(ds, axis=-1)
        dsph = ns - self.sr[None]
        loc = np.einsum("bji,mbj->mbi", self.br, P[:, None] - self.bc[None])   # R^T (p - c)
        q = np.abs(loc) - self.bh[None]
        o = np.maximum(q, 0)
        no = np.linalg.norm(o, axis=-1)
        dbox = no + np.minimum(q.max(-1), 0)
        D = np.concatenate([dsph, dbox], 1)
        j = D.argmin(1)
        d = D[np.arange(len(P)), j]
        if not grad:
            return d
        g = np.zeros_like(P)
        S = len(self.sr)
        m = j < S
        if m.any():
            v = ds[m, j[m]]
            g[m] = v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-300)
        mb = ~m
        if mb.any():
            b = j[mb] - S
            qq, oo, ll = q[mb, b], o[mb, b], loc[mb, b]
            n_ = np.linalg.norm(oo, axis=-1, keepdims=True)
            gl = np.where(n_ > 0, oo / np.maximum(n_, 1e-300), np.eye(3)[qq.argmax(-1)])
            gl = np.where(ll >= 0, gl, -gl)
            g[mb] = np.einsum("bij,bj->bi", self.br[b], gl)
        return d, g


def dense_points(P, spacing=SPACING):
    out = [P[:1]]
    for a, b in zip(P[:-1], P[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / spacing)))
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
    return np.concatenate(out)


def numpy_shortcut(P, f, rng, iters, rho):
    P = P.copy()
    for _ in range(iters):
        s = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
        a, b = np.sort(rng.random(2) * s[-1])
        ia = min(np.searchsorted(s, a, "right") - 1, len(P) - 2)
        ib = min(np.searchsorted(s, b, "right") - 1, len(P) - 2)
        if ia == ib:
            continue
        pa = P[ia] + (a - s[ia]) / (s[ia + 1] - s[ia]) * (P[ia + 1] - P[ia])
        pb = P[ib] + (b - s[ib]) / (s[ib + 1] - s[ib]) * (P[ib + 1] - P[ib])
        if f(dense_points(np.stack([pa, pb]))).min() >= rho:
            P = np.concatenate([P[:ia + 1], pa[None], pb[None], P[ib + 1:]])
    return P


def numpy_chomp(X, f, c):
    """The CHOMP update of chomp_kernel.py, vectorised in numpy (same maths, same settings)."""
    X = X.copy()
    N = len(X)
    dt = 1.0 / (N - 1)
    Ainv = smoothness_metric_inverse(N - 2)
    last_free = None

    def cost(d):
        cc = np.where(d < 0, -d + c.eps / 2, np.where(d < c.eps, (d - c.eps) ** 2 / (2 * c.eps), 0))
        dc = np.where(d < 0, -1.0, np.where(d < c.eps, (d - c.eps) / c.eps, 0))
        return cc, dc

    for it in range(c.iters + 1):
        if c.check_every and (it % c.check_every == 0 or it == c.iters):
            if f(dense_points(X)).min() >= c.rho:
                last_free = X.copy()
        if it == c.iters:
            break
        xi = X[1:-1]
        v = (X[2:] - X[:-2]) / (2 * dt)
        sp = np.linalg.norm(v, axis=1, keepdims=True)
        acc = (X[2:] - 2 * xi + X[:-2]) / dt ** 2
        h = v / np.maximum(sp, 1e-300)
        d, g = f(xi, grad=True)
        cc, dc = cost(d - c.rho)
        gc = dc[:, None] * g
        proj = lambda u: u - np.sum(u * h, 1, keepdims=True) * h
        kap = proj(acc) / np.maximum(sp, 1e-300) ** 2
        G = c.lam * (2 * xi - X[:-2] - X[2:]) / dt
        G += np.where(dc[:, None] != 0, sp * dt * (proj(gc) - cc[:, None] * kap), 0)
        e = X[1:] - X[:-1]
        sl = np.linalg.norm(e, axis=1, keepdims=True)
        he = e / np.maximum(sl, 1e-300)
        dm, gm = f(X[:-1] + 0.5 * e, grad=True)
        _, dcm = cost(dm - c.rho)
        gmc = dcm[:, None] * gm
        pm = 0.5 * sl * (gmc - np.sum(gmc * he, 1, keepdims=True) * he)
        G += pm[1:] + pm[:-1]
        D = (dt / c.eta) * Ainv @ G
        big = np.linalg.norm(D, axis=1).max()
        X[1:-1] = np.clip(xi - (1.0 if big <= c.max_step else c.max_step / big) * D, -1, 1)
    return last_free


class NumpyOMPLExpert:
    def __init__(self, scene, timeout=1.0, resolution=SPACING, shortcut_iters=64):
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
        ou.setLogLevel(ou.LOG_NONE)
        self.f = NumpySDF(scene)
        self.rho = ROBOT_RADIUS + PLAN_MARGIN
        space = ob.RealVectorStateSpace(3)
        space.setBounds(-1.0, 1.0)
        self.ss = og.SimpleSetup(space)
        f, rho = self.f, self.rho
        self.ss.setStateValidityChecker(lambda s: bool(f(np.array([s[0], s[1], s[2]]))[0] >= rho))
        si = self.ss.getSpaceInformation()
        si.setStateValidityCheckingResolution(resolution / space.getMaximumExtent())
        self.ss.setPlanner(og.RRTConnect(si))
        self.ob, self.timeout, self.iters = ob, timeout, shortcut_iters
        self.refiner = default_refiner()

    def plan(self, start, goal, rng):
        si = self.ss.getSpaceInformation()
        s, g = si.allocState(), si.allocState()
        for i in range(3):
            s[i] = float(start[i])
            g[i] = float(goal[i])
        self.ss.clear()
        self.ss.setStartAndGoalStates(s, g)
        if not self.ss.solve(self.timeout) or not self.ss.haveExactSolutionPath():
            return None
        path = self.ss.getSolutionPath()
        X = np.array([path.getState(i)[0:3] for i in range(path.getStateCount())])
        X[0], X[-1] = start, goal
        X = numpy_shortcut(X, self.f, rng, self.iters, self.rho)
        P = resample_uniform(X, N_WAYPOINTS)
        return numpy_chomp(P, self.f, self.refiner)


# ---------------------------------------------------------------- the measurement
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--envs", default="250-259")
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--paths", type=int, default=15, help="expert paths per pair (the dataset uses 15)")
    ap.add_argument("--baseline-pairs", type=int, default=2, help="pairs per env for the slow baseline")
    ap.add_argument("--out", default=None, help="write the numbers as JSON here")
    a = ap.parse_args(argv)
    envs = parse_env_range(a.envs)
    problems = heldout_problems(envs=envs, pairs=a.pairs)
    scenes = {e: make_scene(e) for e in envs}
    # the baseline's numpy sdf is the scene's sdf
    P = np.random.default_rng(0).uniform(-1, 1, (256, 3))
    assert np.allclose(NumpySDF(scenes[envs[0]])(P), reference_sdf(P, scenes[envs[0]]), atol=1e-12)

    ex = Expert()
    p0 = problems[0]
    # ... and the baseline's CHOMP is the same algorithm as ours (same iterate returned)
    from lit_symplan.planners import RRTConnect, shortcut
    X, _ = RRTConnect().solve_polyline(scenes[p0.env_index], p0.start, p0.goal, np.random.default_rng(0))
    P0 = resample_uniform(shortcut(X, scenes[p0.env_index], np.random.default_rng(0)), N_WAYPOINTS)
    ours_path = default_refiner().refine(P0, scenes[p0.env_index]).path
    base_path = numpy_chomp(P0, NumpySDF(scenes[p0.env_index]), default_refiner())
    assert base_path is not None and np.allclose(ours_path, base_path, atol=1e-8), "CHOMP versions differ"
    ex.plan_many(scenes[p0.env_index], p0.start, p0.goal, 2, np.random.default_rng(0))   # JIT warm-up
    rng = np.random.default_rng(0)
    n_ok = n_all = 0
    t = time.perf_counter()
    for p in problems:
        res = ex.plan_many(SceneArrays(scenes[p.env_index]), p.start, p.goal, a.paths, rng)
        n_ok += sum(r.success for r in res)
        n_all += len(res)
    ours_s = time.perf_counter() - t
    ours_ms = 1e3 * ours_s / n_all

    base_problems = [p for p in problems if p.pair_index < a.baseline_pairs]
    bases = {}
    rng = np.random.default_rng(0)
    b_ok = b_all = 0
    t = time.perf_counter()
    for p in base_problems:
        if p.env_index not in bases:
            bases[p.env_index] = NumpyOMPLExpert(scenes[p.env_index])
        for _ in range(a.paths):
            out = bases[p.env_index].plan(p.start, p.goal, rng)
            b_ok += out is not None
            b_all += 1
    base_s = time.perf_counter() - t
    base_ms = 1e3 * base_s / b_all
    rep = {"envs": a.envs, "pairs": a.pairs, "paths_per_pair": a.paths,
           "ours": {"paths": n_all, "success_rate": n_ok / n_all, "ms_per_path": ours_ms,
                    "paths_per_s_per_core": 1e3 / ours_ms},
           "numpy_ompl_baseline": {"paths": b_all, "success_rate": b_ok / b_all, "ms_per_path": base_ms,
                                   "paths_per_s_per_core": 1e3 / base_ms},
           "speedup": base_ms / ours_ms}
    print(json.dumps(rep, indent=2))
    if a.out:
        with open(a.out, "w") as fh:
            json.dump(rep, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
