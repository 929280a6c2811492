"""Tiny expert shards for the Lightning tests (session-scoped, a few seconds to build).

Paths are simple detours, not planner output: the straight line from s to g plus a sine bump
of random height along a random direction normal to g - s; half of each pair's paths are
stored time-reversed (g -> s), as the real generator may do.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from lit_symplan.benchmark import make_scene, training_pairs
from lit_symplan.class_paths import TRUST_ENV
from lit_symplan.constants import N_WAYPOINTS
from lit_symplan.data.shards import save_shard, shard_name

# The test callbacks (ckpt_helpers) live outside lit_symplan: trusted explicitly, as a user would.
os.environ[TRUST_ENV] = ",".join(filter(None, [os.environ.get(TRUST_ENV), "ckpt_helpers"]))

TINY_ENVS = (0, 1, 2, 3, 248, 249, 250)   # 250: a held-out shard, read only by `test`


def detour_paths(start: np.ndarray, goal: np.ndarray, m: int, rng: np.random.Generator) -> np.ndarray:
    """(P, m, 64, 3): straight line + a*sin(pi tau) n, n normal to g - s; odd paths reversed."""
    tau = np.linspace(0.0, 1.0, N_WAYPOINTS)[:, None]
    out = np.empty((len(start), m, N_WAYPOINTS, 3))
    for p, (s, g) in enumerate(zip(start, goal)):
        u = (g - s) / np.linalg.norm(g - s)
        for j in range(m):
            n = rng.normal(size=3)
            n -= n.dot(u) * u
            n /= np.linalg.norm(n)
            path = s + tau * (g - s) + rng.uniform(0.0, 0.3) * np.sin(np.pi * tau) * n
            path[0], path[-1] = s, g
            out[p, j] = path[::-1] if j % 2 else path
    return out


def write_tiny_shards(root, envs=TINY_ENVS, pairs: int = 8, per_pair: int = 4, seed: int = 0):
    rng = np.random.default_rng(seed)
    root.mkdir(parents=True, exist_ok=True)
    for e in envs:
        s, g = training_pairs(e, pairs)
        save_shard(root / shard_name(e), make_scene(e), s, g, detour_paths(s, g, per_pair, rng), env_index=e)
    return root


@pytest.fixture(scope="session")
def tiny_shards(tmp_path_factory):
    """Directory with shards for envs 0-3, 248-249 and held-out 250: 8 pairs x 4 paths each."""
    return write_tiny_shards(tmp_path_factory.mktemp("tiny_shards"))


CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def fit_args(data_root, out_dir, cell: str = "reduced", *extra: str) -> list[str]:
    """CLI args for a quiet tiny-scale run writing only under out_dir."""
    return ["fit", "--config", str(CONFIGS / "cells" / f"{cell}.yaml"), "--config",
            str(CONFIGS / "scale" / "tiny.yaml"),
            "--data.root", str(data_root), "--trainer.default_root_dir", str(out_dir),
            "--trainer.logger", "CSVLogger", "--trainer.logger.save_dir", str(out_dir),
            "--trainer.logger.name", "", "--trainer.logger.version", "run",
            "--trainer.enable_progress_bar", "false", "--trainer.enable_model_summary", "false",
            "--checkpoint.dirpath", str(out_dir / "ckpt"), *extra]


@pytest.fixture(scope="session")
def tiny_run(tiny_shards, tmp_path_factory):
    """One reduced-cell tiny fit through the CLI (5 epochs = 20 steps): its output directory."""
    from lit_symplan.cli.train import make_cli
    out = tmp_path_factory.mktemp("tiny_run")
    make_cli(fit_args(tiny_shards, out, "reduced", "--trainer.max_epochs", "5"))
    return out


@pytest.fixture(scope="session")
def make_fit_args():
    """The fit_args helper as a fixture (``from conftest import`` would find tests/conftest.py)."""
    return fit_args


@pytest.fixture(scope="session")
def tiny_batch(tiny_shards):
    """One training batch (8 rows) from the tiny shards, as the DataModule makes it."""
    from lit_symplan.data import ExpertDataModule
    dm = ExpertDataModule(str(tiny_shards), train_envs=4, val_envs=2, batch_size=8)
    dm.setup("fit")
    return next(iter(dm.train_dataloader()))
