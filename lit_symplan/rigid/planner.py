"""``RigidPlanner``: a trained rigid-body planner, ready to sample pose trajectories.

    planner = RigidPlanner.from_checkpoint("runs/rigid/.../best.ckpt")
    x = planner.sample(scene, start, goal, num_samples=20, steps=8, generator=g)   # (20, 64, 7)

Checkpoints load with ``torch.load(weights_only=True)``; the model is rebuilt from the plain
class_path config in the hyper-parameters (classes inside ``lit_symplan`` only).
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional, Union

import numpy as np
import torch
from torch import nn

from ..geometry.scene import Scene
from ..planner import load_checkpoint_module
from .config import build_rigid_module, rigid_model_config
from .poses import check_poses


class RigidPlanner(nn.Module):
    def __init__(self, field: nn.Module, objective, name: str = "rigid"):
        super().__init__()
        self.field, self.objective, self.name = field, objective, str(name)
        self.eval()

    @classmethod
    def from_module(cls, module) -> "RigidPlanner":
        return cls(module.field, module.objective, module.name)

    @classmethod
    def from_config(cls, *yaml_paths) -> "RigidPlanner":
        if not yaml_paths:
            raise ValueError("from_config needs at least one YAML path")
        return cls.from_module(build_rigid_module(rigid_model_config(yaml_paths), " + ".join(map(str, yaml_paths))))

    @classmethod
    def from_checkpoint(cls, path: Union[str, Path], map_location="cpu") -> "RigidPlanner":
        module = load_checkpoint_module(path, map_location, build_rigid_module)
        return cls.from_module(module)

    @property
    def dtype(self) -> torch.dtype:
        p = next(self.field.parameters(), None)
        return p.dtype if p is not None else torch.float32

    @torch.no_grad()
    def sample(self, scene: Scene, start, goal, num_samples: int = 20, steps: Optional[int] = 8,
               generator: Optional[torch.Generator] = None) -> torch.Tensor:
        """One query: unbatched scene, start/goal (7,) poses -> (num_samples, 64, 7), ends exact."""
        s0, g0 = self._poses(start, goal)
        if s0.dim() != 1:
            raise ValueError(f"start/goal must be single poses (7,), got {tuple(s0.shape)}")
        return self.sample_batch(scene, s0[None], g0[None], num_samples, steps, generator)[0]

    @torch.no_grad()
    def sample_batch(self, scene: Scene, start, goal, num_samples: int = 20, steps: Optional[int] = 8,
                     generator: Optional[torch.Generator] = None) -> torch.Tensor:
        """Q queries in one unbatched scene: start/goal (Q, 7) -> (Q, num_samples, 64, 7), ends exact.

        All Q * num_samples rows are integrated together; rotations are renormalised in the
        output dtype (float64 for float64 queries) and the endpoints set exactly.
        """
        if not isinstance(scene, Scene) or scene.is_batched:
            raise ValueError("sample_batch takes one unbatched Scene (the queries' environment)")
        if num_samples < 1:
            raise ValueError(f"num_samples must be >= 1, got {num_samples}")
        s0, g0 = self._poses(start, goal)
        if s0.dim() != 2:
            raise ValueError(f"start/goal must be (Q, 7), got {tuple(s0.shape)}")
        Q, n, dt = s0.shape[0], s0.shape[0] * num_samples, self.dtype
        rep = scene.to_torch(dtype=dt).repeat(n)
        sc = Scene(*(getattr(rep, k).contiguous() for k in ("sphere_centers", "sphere_radii", "box_centers",
                                                             "box_half_extents", "box_rotations")),
                   sphere_count=torch.full((n,), scene.n_spheres), box_count=torch.full((n,), scene.n_boxes))
        s = s0.to(dt).repeat_interleave(num_samples, 0); g = g0.to(dt).repeat_interleave(num_samples, 0)
        x = self.objective.sample(self.field, sc, s, g, steps=steps, generator=generator).to(s0.dtype)
        x = x.reshape(Q, num_samples, *x.shape[1:])
        x[..., 3:] = x[..., 3:] / torch.linalg.norm(x[..., 3:], dim=-1, keepdim=True)
        x[:, :, 0], x[:, :, -1] = s0[:, None], g0[:, None]
        return x

    @staticmethod
    def _poses(start, goal):
        check_poses("start", start); check_poses("goal", goal)
        s0 = start if isinstance(start, torch.Tensor) else torch.as_tensor(np.asarray(start, np.float64))
        g0 = goal if isinstance(goal, torch.Tensor) else torch.as_tensor(np.asarray(goal, np.float64))
        if s0.shape != g0.shape:
            raise ValueError(f"start and goal shapes differ: {tuple(s0.shape)} / {tuple(g0.shape)}")
        return s0, g0

    def velocity(self, x_t, t, scene: Scene, start, goal) -> torch.Tensor:
        """World (v, omega) (B, 64, 6) for poses x_t (B, 64, 7); scene batched over B."""
        return self.field(x_t, t, scene, start, goal)
