"""A teacher's couplings (x0, Phi(x0)) for reflow, and the DataModule that trains on them.

One shard per environment, in the expert-shard format (``data.shards.save_shard``), with the
teacher's trajectories as ``paths`` (P, D, 64, 3) for P start-goal pairs and D prior draws each,
plus ``x0`` (P, D, 64, 3), the prior draws they were integrated from, and ``free`` (P, D), the
dense check of each. ``couplings.json`` beside them records the teacher (path, sha256), its
prior (std, modes), the sampling steps, draws, seed and environments, and each shard's sha256;
``CouplingDataModule`` refuses a shard whose sha256 is not the manifest's and a model whose
prior is not the teacher's. Written by ``python -m lit_symplan couplings``
(``lightning.distill.build_couplings``).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import lightning.pytorch as pl
import numpy as np
import torch
from torch.utils.data import DataLoader

from ..geometry.scene import Scene
from .manifest import sha256_file
from .shards import load_shard, shard_name

MANIFEST = "couplings.json"
FORMAT = "lit_symplan-couplings-v1"


def read_couplings_manifest(root) -> dict:
    p = Path(root) / MANIFEST
    if not p.is_file():
        raise FileNotFoundError(f"{root}: no {MANIFEST} (write couplings with `python -m lit_symplan "
                                f"couplings --out {root}`)")
    try:
        man = json.loads(p.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{p} is not valid JSON ({exc})") from None
    if man.get("format") != FORMAT:
        raise ValueError(f"{p}: format {man.get('format')!r} is not {FORMAT!r}")
    return man


class _Rows(torch.utils.data.Dataset):
    """(local env, row) items over the stacked couplings of several environments."""

    def __init__(self, env_of_row: np.ndarray):
        self.env_of_row = env_of_row

    def __len__(self) -> int:
        return len(self.env_of_row)

    def __getitem__(self, i: int) -> int:
        return int(i)


class CouplingDataModule(pl.LightningDataModule):
    """Couplings for reflow: batches {paths (B,64,3) = Phi(x0), x0 (B,64,3), start, goal, scene,
    env_index} as ``ExpertDataModule`` makes them, so any objective's loss reads them and
    ``Reflow`` pairs each path with its own x0.

    Args:
        root: a ``couplings`` output directory (shards + couplings.json).
        val_envs: how many of its environments (the last ones) hold out for the validation loss.
        batch_size: rows per training batch.
        only_free: train on the couplings whose teacher trajectory is free only (a filtered
            reflow: no longer the teacher's transport of the whole prior; off by default).
        seed: shuffling seed.
    """

    def __init__(self, root: str, val_envs: int = 2, batch_size: int = 128, only_free: bool = False,
                 seed: int = 0, num_workers: int = 0):
        super().__init__()
        self.save_hyperparameters(logger=False)   # the loggers get the sectioned config (run_record.py)
        self.root = Path(root)
        self.manifest = read_couplings_manifest(self.root)
        # the environments the manifest vouches for (an interrupted `couplings` run resumes later)
        envs = sorted(int(e) for e in self.manifest["sha256"])
        if not 0 <= val_envs < len(envs):
            raise ValueError(f"val_envs must be in 0..{len(envs) - 1} (the couplings hold {len(envs)} "
                             f"environments), got {val_envs}")
        if batch_size < 1:
            raise ValueError(f"batch_size must be >= 1, got {batch_size}")
        self.train_env_ids = envs[:len(envs) - val_envs]
        self.val_env_ids = envs[len(envs) - val_envs:]
        self.batch_size, self.only_free, self.seed = int(batch_size), bool(only_free), int(seed)
        self.num_workers = int(num_workers)
        self.space_name = "r3"
        self._ready = False

    def check_objective(self, objective) -> None:
        """ValueError unless the model's prior is the teacher's (the couplings' x0 law)."""
        want = self.manifest["prior"]
        got = {"prior_std": getattr(objective, "prior_std", None),
               "prior_modes": getattr(objective, "prior_modes", None)}
        if got != want:
            raise ValueError(f"the model's prior {got} is not the teacher's {want} that drew these couplings "
                             f"({self.root})")

    def _load(self, envs: list[int]):
        x0, x1, env_local, scenes = [], [], [], []
        shas = self.manifest["sha256"]
        for i, e in enumerate(envs):
            path = self.root / shard_name(e)
            if sha256_file(path) != shas.get(str(e)):
                raise ValueError(f"coupling shard {path}: sha256 is not the one {MANIFEST} records")
            d = load_shard(path)
            keep = np.asarray(d["free"], bool).reshape(-1) if self.only_free else slice(None)
            a = np.asarray(d["x0"], np.float32).reshape(-1, *d["x0"].shape[2:])[keep]
            b = np.asarray(d["paths"], np.float32).reshape(-1, *d["paths"].shape[2:])[keep]
            x0.append(a)
            x1.append(b)
            env_local.append(np.full(len(a), i, np.int64))
            scenes.append(Scene.from_dict(d))
        stacked = Scene.stack(scenes).to_torch(dtype=torch.float32)
        return (torch.from_numpy(np.concatenate(x0)), torch.from_numpy(np.concatenate(x1)),
                torch.from_numpy(np.concatenate(env_local)), stacked, torch.as_tensor(envs))

    def setup(self, stage: Optional[str] = None) -> None:
        if self._ready:
            return
        self.train = self._load(self.train_env_ids)
        self.val = self._load(self.val_env_ids) if self.val_env_ids else None
        if len(self.train[0]) == 0:
            raise ValueError(f"{self.root}: no training couplings (only_free={self.only_free})")
        self._ready = True

    def _collate(self, data):
        x0, x1, env_local, scenes, env_ids = data

        def collate(rows):
            r = torch.as_tensor(rows, dtype=torch.long)
            local = env_local[r]
            scene = Scene(**{k: getattr(scenes, k)[local] for k in ("sphere_centers", "sphere_radii",
                                                                     "box_centers", "box_half_extents",
                                                                     "box_rotations")},
                          sphere_count=scenes.sphere_count[local], box_count=scenes.box_count[local])
            paths = x1[r]
            return {"paths": paths, "x0": x0[r], "start": paths[:, 0].clone(), "goal": paths[:, -1].clone(),
                    "scene": scene, "env_index": env_ids[local]}
        return collate

    def _loader(self, data, shuffle: bool) -> DataLoader:
        g = torch.Generator().manual_seed(self.seed)
        return DataLoader(_Rows(data[2].numpy()), batch_size=self.batch_size, shuffle=shuffle, generator=g,
                          collate_fn=self._collate(data), num_workers=self.num_workers)

    def train_dataloader(self) -> DataLoader:
        self.setup()
        return self._loader(self.train, shuffle=True)

    def val_dataloader(self):
        self.setup()
        return [] if self.val is None else self._loader(self.val, shuffle=False)

    def state_dict(self) -> dict:
        return {"train_env_ids": list(self.train_env_ids), "val_env_ids": list(self.val_env_ids),
                "seed": self.seed, "train_paths": None if not self._ready else int(len(self.train[0])),
                "manifest_sha256": sha256_file(self.root / MANIFEST), "couplings": str(self.root),
                "teacher": self.manifest.get("teacher")}
