"""Within-environment standard deviation of the obstacle encoder's code across queries (Sec. 5.2).

For environment e with queries q = 1..P, z_eq = field.scene_code(scene_e, s_q, g_q) in R^128, and

    sd_e = mean_j std_q (z_eqj)          (population std over the queries, then mean over channels)

reported as the mean and max over environments. In the world frame the encoder sees only the
obstacles, so sd_e = 0 exactly (the paper: 0.000000), a property of the architecture; in the
reduced frame it sees them in each query's frame and sd_e > 0.
"""
from __future__ import annotations

import numpy as np
import torch

from ..geometry.scene import Scene


@torch.no_grad()
def scene_code_std(field, problems, scenes: dict, dtype=torch.float32, device="cpu") -> dict:
    """field.scene_code over each environment's queries -> {"mean", "max", "per_env", "dim"}."""
    by_env: dict[int, list] = {}
    for p in problems:
        by_env.setdefault(p.env_index, []).append(p)
    per_env = {}
    dim = None
    for e, ps in by_env.items():
        if len(ps) < 2:
            raise ValueError(f"environment {e} has {len(ps)} query; a spread needs at least 2")
        batch = Scene.stack([scenes[e]] * len(ps)).to_torch(dtype=dtype, device=device)
        s = torch.tensor(np.stack([p.start for p in ps]), dtype=dtype, device=device)
        g = torch.tensor(np.stack([p.goal for p in ps]), dtype=dtype, device=device)
        z = field.scene_code(batch, s, g)
        if z.dim() != 2 or z.shape[0] != len(ps):
            raise ValueError(f"scene_code must return (P, D), got {tuple(z.shape)}")
        dim = z.shape[1]
        per_env[int(e)] = float(z.double().std(0, unbiased=False).mean())
    vals = np.array(list(per_env.values()))
    return {"mean": float(vals.mean()), "max": float(vals.max()), "per_env": per_env, "dim": int(dim)}
