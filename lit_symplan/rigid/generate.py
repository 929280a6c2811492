"""``python -m lit_symplan.rigid.generate --config configs/data/rigid_<preset>.yaml [--out DIR]``

Writes one rigid shard per environment (``dataset.write_env``) and ``DIR/manifest.json``.
Config keys (others are an error): seed, envs ('0-49'), pairs_per_env, runs_per_pair,
reversals, expert {max_iterations, timeout (a safety net), range, margin, min_step, refine_iters}, out.
"""
from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from pathlib import Path

import yaml
from tqdm import tqdm

from ..benchmark import parse_env_range
from ..data.shards import atomic_write_json
from .dataset import GENERATOR, write_env
from .expert import RigidExpert

KEYS = {"seed", "envs", "pairs_per_env", "runs_per_pair", "reversals", "expert", "out"}


def load_config(path) -> dict:
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"config {p} does not exist")
    cfg = yaml.safe_load(p.read_text()) or {}
    unknown = set(cfg) - KEYS
    if unknown:
        raise ValueError(f"config {p}: unknown keys {sorted(unknown)} (allowed: {sorted(KEYS)})")
    for k in ("envs", "pairs_per_env", "runs_per_pair"):
        if k not in cfg:
            raise ValueError(f"config {p}: missing key {k!r}")
    cfg.setdefault("seed", 0); cfg.setdefault("reversals", True); cfg.setdefault("expert", {})
    cfg["env_list"] = parse_env_range(cfg["envs"])
    if any(e >= 250 for e in cfg["env_list"]):
        raise ValueError(f"config {p}: envs {cfg['envs']!r} include held-out environments (>= 250)")
    return cfg


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lit_symplan.rigid.generate", description=__doc__.split("\n")[0])
    ap.add_argument("--config", required=True)
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    try:
        cfg = load_config(a.config)
        out = Path(a.out or cfg.get("out") or "data/rigid")
        expert = RigidExpert(**cfg["expert"])
    except (ValueError, FileNotFoundError, TypeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    t0 = time.time()
    total: Counter = Counter()
    for e in tqdm(cfg["env_list"], desc="rigid shards"):
        _, stats = write_env(out, e, cfg["pairs_per_env"], cfg["runs_per_pair"], expert, cfg["seed"],
                             cfg["reversals"])
        total.update(stats or {"skipped_existing": 1})
    atomic_write_json(out / "manifest.json", {
        "generator": GENERATOR, "config": {k: v for k, v in cfg.items() if k != "env_list"},
        "envs": cfg["env_list"], "stats": dict(total), "seconds": time.time() - t0})
    print(f"wrote {len(cfg['env_list'])} rigid shards to {out} ({dict(total)})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
