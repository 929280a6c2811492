"""Held-out evaluation for the rigid body: the paper's protocol on pose trajectories.

For each of the rigid held-out problems (envs 250..299 x 10 pairs by default) a sampler gives
K pose trajectories (64, 7); each is judged by the dense swept-body check (``collision``):

    free      = 100 * mean over all Q*K samples of [clearance >= 0]        (headline)
    best_of_k = 100 * mean over queries of max_k free                      (never conflated)

Samplers: ``geodesic`` (the floor: straight in position, slerp in rotation; deterministic so
K = 1), ``expert`` (``RigidExpert``, one plan per problem, its failures count as not free),
or a learned planner with ``sample(scene, start, goal, num_samples, steps, generator)``.
``results.npz`` holds the keys of docs/design.md (results) with positions (samples (Q,K,64,3),
start/goal (Q,3))
plus samples_pose (Q,K,64,7), start_pose/goal_pose (Q,7), solved (Q,K), so every free flag is
recheckable from the file (``recheck``).

    python -m lit_symplan.eval.rigid --planner geodesic|expert [--envs 250-299] [--pairs 10] [--out DIR]
    python -m lit_symplan.eval.rigid --ckpt CKPT [--samples 20] [--steps 8] [--out DIR]
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from ..benchmark import make_scene, parse_env_range
from ..benchmark.rigid_problems import rigid_heldout_problems
from ..constants import N_WAYPOINTS, ROBOT_RADIUS, SPACING
from ..data.shards import atomic_write_bytes, atomic_write_json
from ..geometry.body import L_BODY_OFFSETS
from ..geometry.pose_collision import pose_clearance, pose_clearance_multi
from ..geometry.poses import geodesic_trajectory
from ..geometry.scene import SCENE_KEYS, Scene
from ..planners.rigid_expert import RigidExpert
from .metrics import best_of_k, free_rate
from .paper import REPLICATIONS

_ROWS = REPLICATIONS["rigid"]["rows"]
PAPER = {"floor": REPLICATIONS["rigid"]["floor"], "world_20ep": _ROWS["20 ep."][0],
         "reduced_20ep": _ROWS["20 ep."][1], "world_best": _ROWS["155/159 ep."][0],
         "reduced_best": _ROWS["155/159 ep."][1]}


def evaluate_rigid(sample_fn, problems, samples: int, desc: str = "rigid eval", progress: bool = True):
    """sample_fn(scene, starts (P,7), goals (P,7), k) -> ((P, k, 64, 7), solved (P, k)) per env.

    Problems are grouped by environment (one call per environment, so learned planners batch
    all of an environment's queries x samples); the results keep the problems' order.
    """
    envs = sorted({p.env_index for p in problems})
    scenes = {e: make_scene(e) for e in envs}
    pos = {e: i for i, e in enumerate(envs)}
    Q = len(problems)
    X, solved = np.zeros((Q, samples, N_WAYPOINTS, 7)), np.zeros((Q, samples), bool)
    clr, secs = np.zeros((Q, samples)), np.zeros(Q)
    for e in tqdm(envs, desc=desc, disable=not progress):
        idx = [i for i, p in enumerate(problems) if p.env_index == e]
        S, G = np.stack([problems[i].start for i in idx]), np.stack([problems[i].goal for i in idx])
        t0 = time.perf_counter()
        x, ok = sample_fn(scenes[e], S, G, samples)
        secs[idx] = (time.perf_counter() - t0) / len(idx)
        x = np.asarray(x, np.float64)
        X[idx] = x
        solved[idx] = np.asarray(ok, bool)
        clr[idx] = pose_clearance(x, scenes[e])
    st = Scene.stack([scenes[e] for e in envs])
    d = {k: np.asarray(getattr(st, k)) for k in SCENE_KEYS}
    d.update(sphere_count=np.asarray(st.sphere_count), box_count=np.asarray(st.box_count),
             robot_radius=np.float64(ROBOT_RADIUS), spacing=np.float64(SPACING),
             env_index=np.array(envs, np.int64), query_env=np.array([pos[p.env_index] for p in problems]),
             pair_index=np.array([p.pair_index for p in problems]),
             start_pose=np.stack([p.start for p in problems]), goal_pose=np.stack([p.goal for p in problems]),
             samples_pose=X, samples=X[..., :3], clearance=clr, solved=solved,
             free=solved & (clr >= 0), seconds=secs, body_offsets=np.asarray(L_BODY_OFFSETS),
             state_space=np.array("se3"))
    d["start"] = d["start_pose"][:, :3]
    d["goal"] = d["goal_pose"][:, :3]
    return d


def summarize(d) -> dict:
    return {"free": free_rate(d["free"]), "best_of_k": best_of_k(d["free"]),
            "queries": int(d["free"].shape[0]), "samples_per_query": int(d["free"].shape[1]),
            "mean_clearance": float(np.mean(d["clearance"])),
            "s_per_query": float(np.mean(d["seconds"]))}


def recheck(d) -> np.ndarray:
    """Recompute every free flag from the stored arrays (Q, K)."""
    st = Scene.from_dict(d)
    X = d["samples_pose"]
    Q, K = X.shape[:2]
    c = pose_clearance_multi(X.reshape(Q * K, *X.shape[2:]), np.repeat(d["query_env"], K), st,
                             float(d["spacing"]), float(d["robot_radius"]), d["body_offsets"])
    return d["solved"] & (c.reshape(Q, K) >= 0)


def geodesic_sampler(scene, starts, goals, k):
    x = geodesic_trajectory(starts, goals)                               # (P, 64, 7)
    return np.repeat(x[:, None], k, 1), np.ones((len(starts), k), bool)


def expert_sampler(expert: RigidExpert, seed: int = 0):
    rng = np.random.default_rng(seed)

    def fn(scene, starts, goals, k):
        out, ok = [], []
        for s, g in zip(starts, goals):
            for _ in range(k):
                r = expert.plan(scene, s, g, rng)
                out.append(r.path if r.path is not None else geodesic_trajectory(s, g))
                ok.append(r.success)
        return np.stack(out).reshape(len(starts), k, N_WAYPOINTS, 7), np.array(ok).reshape(len(starts), k)
    return fn


def learned_sampler(planner, steps: int, seed: int = 0):
    g = torch.Generator().manual_seed(seed)

    def fn(scene, starts, goals, k):
        scenes = Scene.stack([scene] * len(starts))               # one environment, every query
        x = planner.sample_batch(scenes, starts, goals, num_samples=k, steps=steps, generator=g)
        return x.detach().double().cpu().numpy(), np.ones(x.shape[:2], bool)
    return fn


def save(out: Path, d: dict, meta: dict) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(out / "results.npz", lambda f: np.savez(f, **d))
    m = {**summarize(d), **meta, "paper": PAPER}
    atomic_write_json(out / "metrics.json", m)
    return m


def run(args, planner=None) -> dict:
    """``evaluate`` for the rigid body: args as ``cli.evaluate`` parses them; ``planner`` a loaded
    pose planner (else ``args.planner`` names geodesic or expert). Writes DIR/results.npz and
    metrics.json; returns the metrics."""
    if args.clutter is not None or args.training_pairs or args.seen_envs:
        raise ValueError("--clutter, --training-pairs and --seen-envs are for the point mass; the rigid "
                         "body is evaluated on its held-out problems")
    envs = parse_env_range(args.envs)
    if args.pairs < 1:
        raise ValueError(f"--pairs must be >= 1, got {args.pairs}")
    problems = rigid_heldout_problems(envs=envs, pairs=args.pairs)
    if planner is not None:
        fn, k, name = learned_sampler(planner, args.steps, args.seed), args.samples or 20, planner.name
    elif args.planner == "geodesic":
        fn, k, name = geodesic_sampler, args.samples or 1, "geodesic"
    elif args.planner == "expert":
        expert = RigidExpert(max_iterations=args.max_iterations, timeout=args.timeout)
        fn, k, name = expert_sampler(expert, args.seed), args.samples or 1, "rigid_expert"
    else:
        raise ValueError(f"unknown rigid planner {args.planner!r}; choose from geodesic, expert")
    torch.set_num_threads(1)
    d = evaluate_rigid(fn, problems, k, desc=name, progress=not args.no_progress)
    meta = {"domain": "rigid", "planner": name, "envs": args.envs, "pairs": args.pairs, "steps": args.steps,
            "seed": args.seed}
    out = Path(args.out) if args.out else Path("results") / (args.cell or name)
    return {**save(out, d, meta), "out": str(out)}
