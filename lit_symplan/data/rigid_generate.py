"""Rigid-body expert data: ``python -m lit_symplan generate --config configs/data/rigid_<preset>.yaml``.

A data preset with ``space: se3`` comes here. Writes one rigid shard per environment
(``rigid_shards.write_env``), one after another, and ``DIR/manifest.json``. Config keys
(others are an error): space, seed, envs ('0-49'), pairs_per_env, runs_per_pair, reversals,
expert {max_iterations, timeout (a safety net), range, margin, min_step, refine_iters}, out.
"""
from __future__ import annotations

import hashlib
import json
import time
from collections import Counter
from pathlib import Path

from tqdm import tqdm

from ..benchmark import parse_env_range
from ..constants import HELDOUT_START
from ..planners.rigid_expert import RigidExpert
from .config import read_mapping
from .manifest import FORMAT, sha256_file
from .rigid_shards import GENERATOR, write_env
from .shards import atomic_write_json

KEYS = {"space", "seed", "envs", "pairs_per_env", "runs_per_pair", "reversals", "expert", "out"}


def load_config(path) -> dict:
    cfg = read_mapping(path, KEYS, ("envs", "pairs_per_env", "runs_per_pair"))
    p = Path(path)
    cfg.setdefault("seed", 0)
    cfg.setdefault("reversals", True)
    cfg.setdefault("expert", {})
    cfg["env_list"] = parse_env_range(cfg["envs"])
    if any(e >= HELDOUT_START for e in cfg["env_list"]):
        raise ValueError(f"config {p}: envs {cfg['envs']!r} include held-out environments (>= "
                         f"{HELDOUT_START})")
    return cfg


def generate(config_path, out=None, progress: bool = True) -> int:
    """Generate the rigid preset at ``config_path`` into ``out`` (default: its ``out``); exit status."""
    cfg = load_config(config_path)
    out = Path(out or cfg.get("out") or "data/rigid")
    try:
        expert = RigidExpert(**cfg["expert"])
    except TypeError as e:
        raise ValueError(f"config {config_path}: bad expert settings ({e})") from None
    t0 = time.time()
    total: Counter = Counter()
    envs = {}
    for e in tqdm(cfg["env_list"], desc="rigid shards", disable=not progress):
        path, stats = write_env(out, e, cfg["pairs_per_env"], cfg["runs_per_pair"], expert, cfg["seed"],
                                cfg["reversals"])
        total.update(stats or {"skipped_existing": 1})
        envs[str(e)] = {"split": "train", "shard": path.name, "sha256": sha256_file(path)}
    config = {k: v for k, v in cfg.items() if k != "env_list"}
    # the point-mass manifest's keys, so ExpertDataModule checks every shard's sha256 here too
    atomic_write_json(out / "manifest.json", {
        "format": FORMAT, "state_space": "se3", "generator": GENERATOR, "config": config,
        "config_hash": hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest(),
        "layout": {"rows": "a pair, then its time reversal when reversals is set"},
        "splits": {"train": cfg["env_list"]}, "envs": envs, "stats": dict(total), "complete": True,
        "wall_seconds": time.time() - t0})
    print(f"wrote {len(cfg['env_list'])} rigid shards to {out} ({dict(total)})")
    return 0
