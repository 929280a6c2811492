"""The held-out evaluation protocol (Sec. 4.1): the same problems for every planner.

Default: envs 250..299 x 10 start-goal pairs = 500 problems; learned planners draw 20 samples per
problem with 8 Euler steps, classical planners one run per problem. Every sample is checked on the
path densely resampled at spacing 0.01 (``metrics.score_paths``: the state space's own check),
never at the waypoints alone.

Nothing here knows a state's size: the state space (``geometry.spaces``; a sampler's ``space``
unless given) says D, the problems, the dense check and the geodesic.

* ``problem_set(envs, pairs, clutter, space=...)`` -> (problems, {env: scene}); ``clutter=N``
  builds freshly generated layouts with N obstacles (half spheres, half boxes) for the clutter
  sweep.
* ``evaluate_sampler(sampler, ...)``: anything with ``sample_batch(scenes, start, goal, num_samples,
  steps, generator) -> (Q, K, 64, D)`` (``lit_symplan.Planner``, the floors), all queries of one
  environment per call (``chunk`` environments at a time).
* ``evaluate_classical(planner, ...)``: anything with ``plan(scene, start, goal, rng) -> PlanResult``.
  A failure without a path stores the geodesic with ``solved = False``.
Both return a validated results mapping (results.py).
"""
from __future__ import annotations

import platform
import time

import numpy as np
import torch

from ..benchmark import DEFAULT_SEED, Problem, clutter_counts
from ..benchmark.streams import heldout_problems_for, scene_for, training_pairs_for
from ..constants import HELDOUT_ENVS, HELDOUT_PAIRS, MAX_PAIRS, MAX_SAMPLES, N_WAYPOINTS
from ..geometry.scene import Scene
from ..geometry.spaces import Euclidean3, StateSpace
from ..geometry.validate import check_bounded
from .metrics import score_paths
from .results import build_results

ENDPOINT_TOL = 1e-3


def problem_set(envs=HELDOUT_ENVS, pairs: int = HELDOUT_PAIRS, clutter: int | None = None,
                seed: int = DEFAULT_SEED, training: bool = False, space: StateSpace = Euclidean3()):
    """Held-out problems of ``space`` and their scenes; clutter=N regenerates every layout with N
    obstacles.

    training=True takes each environment's first ``pairs`` *training* pairs instead (the stream
    ``generate`` draws a dataset's pairs from, so they are the pairs a model trained on that
    environment saw, given pairs <= the dataset's pairs_per_env): the fitting ladder's "own
    pairs" rung. Those are never the held-out protocol."""
    if pairs < 1:
        raise ValueError(f"pairs must be >= 1, got {pairs}")
    check_bounded("pairs", pairs, MAX_PAIRS, "MAX_PAIRS")
    kw = {}
    if clutter is not None:
        if clutter < 0:
            raise ValueError(f"clutter must be >= 0 obstacles, got {clutter}")
        n_s, n_b = clutter_counts(int(clutter))
        kw = dict(n_spheres=n_s, n_boxes=n_b)
    envs = [int(e) for e in envs]
    scenes = {e: scene_for(space, e, seed=seed, **kw) for e in envs}
    if training:
        if clutter is not None:
            raise ValueError("training pairs exist only for the generated layouts, not with clutter")
        problems = []
        for e in envs:
            s, g = training_pairs_for(space, e, pairs, seed, scene=scenes[e])
            problems.extend(Problem(e, s[i], g[i], i) for i in range(pairs))
        return problems, scenes
    problems = heldout_problems_for(space, envs, pairs, seed, **kw)
    return problems, scenes


def check_seen_envs(envs, allow: bool) -> str:
    """'heldout' if every environment is held out (250..299), else 'seen'; a seen environment
    (training or validation, < 250) is refused unless ``allow`` (evaluate's --seen-envs)."""
    seen = [int(e) for e in envs if int(e) not in HELDOUT_ENVS]
    if seen and not allow:
        lo, hi = HELDOUT_ENVS.start, HELDOUT_ENVS.stop - 1
        raise ValueError(f"environment {seen[0]} is a training/validation environment, not held out "
                         f"({lo}-{hi}): pass --seen-envs to evaluate on seen environments "
                         f"(labelled scenes=seen, never the held-out protocol)")
    return "seen" if seen else "heldout"


def _validate_scenes(problems, scenes: dict, space: StateSpace) -> None:
    """Every problem's scene exists and is well formed (Scene.validate), named by environment,
    and every problem's start and goal are states of ``space``."""
    bad = [p for p in problems if np.shape(p.start) != (space.dim,) or np.shape(p.goal) != (space.dim,)]
    if bad:
        raise ValueError(f"problem {bad[0]!r} is not a query in {space!r} (states of {space.dim} numbers)")
    for e in sorted({p.env_index for p in problems}):
        if e not in scenes:
            raise ValueError(f"no scene for environment {e}")
        try:
            scenes[e].validate()
        except ValueError as exc:
            raise ValueError(f"environment {e}: {exc}") from None


def device_name(device=None) -> str:
    """The machine in words: the GPU's name, or the CPU model and the threads torch uses."""
    dev = torch.device(device) if device is not None else torch.device("cpu")
    if dev.type == "cuda" and torch.cuda.is_available():
        return f"GPU {torch.cuda.get_device_name(dev)}"
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"CPU {cpu} ({torch.get_num_threads()} torch threads)"


def _sampler_device(sampler):
    params = getattr(sampler, "parameters", None)
    if callable(params):
        for p in params():
            return p.device
    return torch.device("cpu")


def _group_by_env(problems):
    order = []
    groups: dict[int, list[int]] = {}
    for i, p in enumerate(problems):
        if p.env_index not in groups:
            order.append(p.env_index)
            groups[p.env_index] = []
        groups[p.env_index].append(i)
    return order, groups


def _progress(total, desc, enabled):
    from tqdm.auto import tqdm
    return tqdm(total=total, desc=desc, unit="query", disable=not enabled, leave=False)


def space_of(planner, space: StateSpace | None = None) -> StateSpace:
    """``space`` if given, else the planner's (``planner.space``), else the point mass."""
    return space if space is not None else getattr(planner, "space", None) or Euclidean3()


def prepare(planner, problems, scenes: dict, samples: int, space: StateSpace | None) -> StateSpace:
    """The checks every evaluation starts with (samples >= 1, some problems, their scenes and
    states) -> the run's state space (``space_of``)."""
    if samples < 1:
        raise ValueError(f"samples must be >= 1, got {samples}")
    check_bounded("samples", samples, MAX_SAMPLES, "MAX_SAMPLES")
    if not problems:
        raise ValueError("no problems to evaluate")
    space = space_of(planner, space)
    _validate_scenes(problems, scenes, space)
    return space


def evaluate_sampler(sampler, problems, scenes: dict, samples: int = 20, steps: int = 8, seed: int = 0,
                     chunk: int = 1, progress: bool = True, kind: str = "learned", name: str | None = None,
                     dtype=torch.float32, warmup: bool = True, sample_kwargs: dict | None = None,
                     space: StateSpace | None = None) -> dict:
    """Run a batch sampler over the problems, ``chunk`` environments per ``sample_batch`` call.

    sample_kwargs: extra keyword arguments of every ``sample_batch`` call (e.g. ``guidance``).
    space: the state space (default ``space_of(sampler)``); samples are (Q, K, 64, space.dim).

    seconds[q] = wall time of the call that produced q's samples / queries in that call, after one
    untimed warm-up call (``warmup``); GPU work is synchronised before the clock is read.
    """
    if chunk < 1:
        raise ValueError(f"chunk must be >= 1 environments, got {chunk}")
    space = prepare(sampler, problems, scenes, samples, space)
    D = space.dim
    device = _sampler_device(sampler)
    gen = torch.Generator().manual_seed(int(seed))   # CPU: the objectives draw their noise on the CPU
    env_order, groups = _group_by_env(problems)
    env_pos = {e: i for i, e in enumerate(env_order)}
    Q = len(problems)
    out = np.zeros((Q, samples, N_WAYPOINTS, D), np.float32)
    seconds = np.zeros(Q)
    start = np.stack([p.start for p in problems]).astype(np.float64)
    goal = np.stack([p.goal for p in problems]).astype(np.float64)
    bar = _progress(Q, getattr(sampler, "name", None) or type(sampler).__name__, progress)
    with torch.no_grad():
        if warmup:   # one untimed call, so lazy initialisation / kernel compilation is not billed to a query
            i0 = groups[env_order[0]][0]
            sampler.sample_batch(Scene.stack([scenes[problems[i0].env_index]]).to_torch(dtype=dtype,
                                                                                        device=device),
                                 torch.as_tensor(start[i0:i0 + 1], dtype=dtype, device=device),
                                 torch.as_tensor(goal[i0:i0 + 1], dtype=dtype, device=device),
                                 num_samples=1, steps=steps, generator=torch.Generator().manual_seed(0),
                                 **(sample_kwargs or {}))
        for c in range(0, len(env_order), chunk):
            idx = [i for e in env_order[c:c + chunk] for i in groups[e]]
            batch = Scene.stack([scenes[problems[i].env_index] for i in idx]).to_torch(dtype=dtype,
                                                                                       device=device)
            s = torch.as_tensor(start[idx], dtype=dtype, device=device)
            g = torch.as_tensor(goal[idx], dtype=dtype, device=device)
            if device.type == "cuda":
                torch.cuda.synchronize(device)
            t0 = time.perf_counter()
            x = sampler.sample_batch(batch, s, g, num_samples=samples, steps=steps, generator=gen,
                                     **(sample_kwargs or {}))
            if device.type == "cuda":
                torch.cuda.synchronize(device)
            dt = time.perf_counter() - t0
            x = torch.as_tensor(x)
            if tuple(x.shape) != (len(idx), samples, N_WAYPOINTS, D):
                raise ValueError(f"sample_batch returned shape {tuple(x.shape)}, expected "
                                 f"{(len(idx), samples, N_WAYPOINTS, D)}")
            out[idx] = x.detach().float().cpu().numpy()
            seconds[idx] = dt / len(idx)
            bar.update(len(idx))
    bar.close()
    # Endpoints must be pinned (a sampler that moves them is a bug, not a plan); the stored
    # endpoints are then the query's own, so float32 rounding cannot shift them.
    dev = max(np.abs(out[:, :, 0] - start[:, None]).max(), np.abs(out[:, :, -1] - goal[:, None]).max())
    if dev > ENDPOINT_TOL:
        raise ValueError(f"sampler returned paths whose endpoints miss start/goal by {dev:.3g} "
                         f"(> {ENDPOINT_TOL:g}); samples must be pinned to the query")
    out[:, :, 0] = start[:, None].astype(np.float32)
    out[:, :, -1] = goal[:, None].astype(np.float32)
    return _finish(problems, scenes, env_order, env_pos, out, seconds, None,
                   name or getattr(sampler, "name", type(sampler).__name__), kind, device_name(device), space)


def evaluate_classical(planner, problems, scenes: dict, samples: int = 1, seed: int = 0,
                       progress: bool = True, name: str | None = None, warmup: bool = True,
                       infos: list | None = None, space: StateSpace | None = None) -> dict:
    """Run a classical planner once per sample; rng per query is seeded by (seed, query index).
    Paths are (64, space.dim) (``space`` default ``space_of(planner)``).

    infos: a list to append each query's ``PlanResult.info`` of its first sample to (with
    ``reason``), e.g. the hybrid planner's stage per query.

    seconds[q] = wall time of q's plan() calls, after one untimed warm-up plan (numba compilation
    of a planner's kernels would otherwise be billed to the first query).
    """
    space = prepare(planner, problems, scenes, samples, space)
    env_order, _ = _group_by_env(problems)
    env_pos = {e: i for i, e in enumerate(env_order)}
    Q = len(problems)
    out = np.zeros((Q, samples, N_WAYPOINTS, space.dim))
    solved = np.zeros((Q, samples), bool)
    seconds = np.zeros(Q)
    bar = _progress(Q, name or getattr(planner, "name", type(planner).__name__), progress)
    if warmup:
        warm_up_planner(planner, scenes[problems[0].env_index], problems[0])
    for q, p in enumerate(problems):
        out[q], solved[q], seconds[q], info = plan_query(planner, scenes[p.env_index], p, samples, seed, q,
                                                         space)
        if infos is not None:
            infos.append(info)
        bar.update(1)
    bar.close()
    return _finish(problems, scenes, env_order, env_pos, out, seconds, solved,
                   name or getattr(planner, "name", type(planner).__name__), "classical",
                   f"{device_name('cpu')}, one query at a time", space)


def warm_up_planner(planner, scene, problem) -> None:
    """One untimed run, so numba compilation is not billed to a query: ``planner.warm_up`` when
    the planner has one (the hybrid runs each of its stages), else one ``plan``."""
    run = getattr(planner, "warm_up", None) or planner.plan
    run(scene, np.asarray(problem.start), np.asarray(problem.goal), np.random.default_rng(0))


def plan_query(planner, scene, p, samples: int, seed: int, q: int, space: StateSpace | None = None):
    """``samples`` plans of problem p (query index q, rng seeded by (seed, q)) -> (paths (K, 64, D),
    solved (K,), seconds, the first plan's info with its ``reason``). A failure without a path
    stores the space's geodesic with solved False."""
    space = space_of(planner, space)
    D = space.dim
    rng = np.random.default_rng([int(seed), q])
    out = np.zeros((samples, N_WAYPOINTS, D))
    solved = np.zeros(samples, bool)
    info = {}
    t0 = time.perf_counter()
    for k in range(samples):
        res = planner.plan(scene, np.asarray(p.start), np.asarray(p.goal), rng)
        out[k], solved[k] = result_path(res, p, space)
        if k == 0:
            info = {**res.info, "reason": res.reason}
    return out, solved, time.perf_counter() - t0, info


def result_path(res, p, space: StateSpace) -> tuple[np.ndarray, bool]:
    """A PlanResult's (64, D) path and success; a failure without a usable path stores the
    space's geodesic between the problem's ends, unsolved."""
    path = None if res.path is None else np.asarray(res.path, np.float64)
    if path is None or path.shape != (N_WAYPOINTS, space.dim) or not np.all(np.isfinite(path)):
        ends = [torch.as_tensor(np.asarray(x, np.float64))[None] for x in (p.start, p.goal)]
        return space.geodesic(*ends, N_WAYPOINTS)[0].numpy(), False
    return path, bool(res.success)


def plan_queries_batched(planner, scenes: dict, problems, seed: int, qs, space: StateSpace):
    """Problems planned together by ``planner.plan_batch`` (one plan each, query q's rng seeded by
    (seed, q) as in ``plan_query``) -> per query (paths (1, 64, D), solved (1,), seconds, info),
    seconds being what ``plan_batch`` bills the query (its share of the batched work)."""
    rngs = [np.random.default_rng([int(seed), int(q)]) for q in qs]
    results = planner.plan_batch([scenes[p.env_index] for p in problems],
                                 np.stack([np.asarray(p.start, np.float64) for p in problems]),
                                 np.stack([np.asarray(p.goal, np.float64) for p in problems]), rngs)
    out = []
    for res, p in zip(results, problems):
        path, ok = result_path(res, p, space)
        out.append((path[None], np.array([ok]), float(res.seconds), {**res.info, "reason": res.reason}))
    return out


def _finish(problems, scenes, env_order, env_pos, samples, seconds, solved, name, kind, device,
            space: StateSpace) -> dict:
    scene_list = [scenes[e] for e in env_order]
    stacked = Scene.stack([s.to_numpy() for s in scene_list])
    query_env = np.array([env_pos[p.env_index] for p in problems], np.int64)
    clearance = score_paths(samples, query_env, stacked, space=space)
    return build_results(scene_list, env_order, query_env,
                         np.stack([p.start for p in problems]), np.stack([p.goal for p in problems]),
                         samples, clearance, seconds, solved=solved,
                         pair_index=[p.pair_index for p in problems], planner_name=name, kind=kind,
                         device=device, space=space)

