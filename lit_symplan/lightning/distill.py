"""Couplings from a trained planner, for reflow (``objectives.reflow``, ``data.couplings``).

    build_couplings(planner, out, envs, pairs, draws, steps, seed)

For every environment, ``pairs`` of its training start-goal pairs (the stream ``generate`` draws
from, ``benchmark.training_pairs``), ``draws`` prior draws x0 each from the planner's own prior
(seeded per environment), integrated with ``steps`` Euler steps of the planner's field into
Phi(x0), densely checked. Resumable: an environment whose shard the manifest already vouches for
is skipped; the manifest is rewritten atomically after each environment.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from ..benchmark import make_scene, training_pairs
from ..data.couplings import FORMAT, MANIFEST
from ..data.manifest import sha256_file
from ..data.shards import atomic_write_json, save_shard, shard_name
from ..geometry.scene import Scene
from ..scene_memo import memoized_scene_encoding

MAX_DRAWS, MAX_PAIRS = 1000, 100_000


def _check(name: str, v: int, hi: int) -> int:
    if not 1 <= int(v) <= hi:
        raise ValueError(f"{name} must be in 1..{hi}, got {v}")
    return int(v)


def couple_env(planner, env: int, pairs: int, draws: int, steps: int, seed: int):
    """(start (P,3), goal (P,3), x0 (P,D,64,3), x1 (P,D,64,3), scene) for one environment."""
    from ..eval.metrics import score_paths
    from ..planner import gather_scene
    scene = make_scene(env)
    s, g = training_pairs(env, pairs, scene=scene)
    gen = torch.Generator().manual_seed(seed * 1_000_003 + env)
    S = torch.as_tensor(s, dtype=planner.dtype).repeat_interleave(draws, 0)
    G = torch.as_tensor(g, dtype=planner.dtype).repeat_interleave(draws, 0)
    sc = planner._scene(Scene.stack([scene]))
    rows = torch.zeros(len(S), dtype=torch.long)
    with torch.no_grad(), memoized_scene_encoding(planner.field):
        x0 = planner.objective.prior(S, G, gen, planner.space)
        x1 = planner.objective.sample(planner.field, gather_scene(sc, rows), S, G, steps=steps, x0=x0,
                                      space=planner.space)
    x0 = x0.double().numpy().reshape(pairs, draws, *x0.shape[1:])
    x1 = x1.double().numpy().reshape(pairs, draws, *x1.shape[1:])
    free = score_paths(x1, np.zeros(pairs, np.int64), Scene.stack([scene])) >= 0
    return s, g, x0, x1, free, scene


def build_couplings(planner, out, envs, pairs: int = 200, draws: int = 2, steps: int = 8, seed: int = 0,
                    teacher: str | None = None, progress: bool = True) -> dict:
    """Write (or resume) the couplings of ``planner`` under ``out``; returns the manifest."""
    if planner.space.name != "r3":
        raise ValueError(f"couplings are built for the point mass; the planner plans in {planner.space!r}")
    pairs, draws = _check("pairs", pairs, MAX_PAIRS), _check("draws", draws, MAX_DRAWS)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    obj = planner.objective
    prior = {"prior_std": getattr(obj, "prior_std", None), "prior_modes": getattr(obj, "prior_modes", None)}
    teacher_rec = None if teacher is None else {"ckpt": str(Path(teacher).resolve()),
                                                 "sha256": sha256_file(Path(teacher))}
    config = {"pairs": pairs, "draws": draws, "steps": int(steps), "seed": int(seed)}
    man_path = out / MANIFEST
    if man_path.exists():
        from ..data.couplings import read_couplings_manifest
        man = read_couplings_manifest(out)
        for k, want in (("config", config), ("prior", prior), ("teacher", teacher_rec)):
            if man.get(k) != want:
                raise ValueError(f"{out} holds couplings made with {k} {man.get(k)}, not {want}: "
                                 f"choose another --out")
    else:
        man = {"format": FORMAT, "teacher": teacher_rec, "prior": prior, "config": config, "envs": [],
               "sha256": {}, "free": {}}
    envs = [int(e) for e in envs]
    man["envs"] = envs
    for e in tqdm(envs, desc="couplings", unit="env", disable=not progress):
        path = out / shard_name(e)
        if str(e) in man["sha256"] and path.exists() and sha256_file(path) == man["sha256"][str(e)]:
            continue
        s, g, x0, x1, free, scene = couple_env(planner, e, pairs, draws, steps, seed)
        save_shard(path, scene, s, g, x1, e, x0=x0, free=free)
        man["sha256"][str(e)] = sha256_file(path)
        man["free"][str(e)] = float(100.0 * free.mean())
        atomic_write_json(man_path, man)
    atomic_write_json(man_path, man)
    return man
