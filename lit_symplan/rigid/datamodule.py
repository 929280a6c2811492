"""Rigid shards as a LightningDataModule: the point-mass ``ExpertDataModule`` with pose paths.

Environment selection, validation split, (seed, epoch) shuffling, loaders and resume checks
are the point-mass module's (inherited). What differs: items are pose trajectories (64, 7)
read from ``paths_pose`` (only the ``n_valid`` distinct runs of each row), held in memory as
float32 (a CPU-scale rigid set is a few MB), and the batch is

    {"paths": (B, 64, 7) world poses, "start": (B, 7), "goal": (B, 7) (the paths' own ends),
     "scene": torch float32 Scene batched over B, "env_index": (B,) long}.
"""
from __future__ import annotations

from typing import Optional

import numpy as np
import torch
from torch.utils.data import Dataset

from ..data.datamodule import ExpertDataModule, SceneCollate
from ..geometry.scene import Scene
from .dataset import load_rigid_shard


class PosePaths(Dataset):
    """(local env, path (64, 7) float32) items from in-memory arrays."""

    def __init__(self, paths: list[np.ndarray], local_env: list[int]):
        self.paths = np.concatenate(paths, 0) if paths else np.zeros((0, 64, 7), np.float32)
        self.local = np.concatenate([np.full(len(p), e, np.int64) for p, e in zip(paths, local_env)]) \
            if paths else np.zeros(0, np.int64)

    def __len__(self) -> int:
        return len(self.paths)

    def __getitem__(self, i: int):
        return int(self.local[i]), self.paths[i]


class RigidDataModule(ExpertDataModule):
    """Rigid expert shards (``lit_symplan.rigid.dataset``) for training and validation.

    Args as ``ExpertDataModule`` (root, train_envs, val_envs, batch_size, num_workers, seed,
    paths_per_pair, pairs_per_env, val_paths_per_pair); no float32 disk cache is built.
    """

    def prepare_data(self) -> None:
        for e in self.env_ids:
            load_rigid_shard(self.shards[e])          # ValueError naming a bad shard, up front

    def setup(self, stage: Optional[str] = None) -> None:
        if self._ready:
            return
        hp = self.hparams
        scenes, self._poses = [], {}
        for e in self.env_ids:
            d = load_rigid_shard(self.shards[e])
            scenes.append(Scene.from_dict(d))
            self._poses[e] = (d["paths_pose"].astype(np.float32), d["n_valid"].astype(np.int64))
        self.scenes = Scene.stack(scenes).to_torch(dtype=torch.float32)
        self.scene_env_index = torch.as_tensor(self.env_ids, dtype=torch.long)
        self.train_set = self._pose_set(self.train_env_ids, hp.paths_per_pair, hp.pairs_per_env, 0)
        self.val_set = (self._pose_set(self.val_env_ids, hp.val_paths_per_pair, hp.pairs_per_env,
                                       len(self.train_env_ids)) if self.val_env_ids else None)
        self._ready = True

    def _pose_set(self, envs, per_cap, pairs_cap, offset: int) -> PosePaths:
        out = []
        for e in envs:
            X, nv = self._poses[e]
            P = len(X) if pairs_cap is None else min(len(X), pairs_cap)
            rows = []
            for p in range(P):
                k = int(nv[p]) if per_cap is None else min(int(nv[p]), per_cap)
                rows.append(X[p, :k])
            out.append(np.concatenate(rows, 0))
        return PosePaths(out, list(range(offset, offset + len(envs))))

    def collate(self) -> SceneCollate:
        # the point-mass collate is shape-agnostic: (B, 64, 7) poses go through unchanged
        return SceneCollate(self.scenes, self.scene_env_index)
