"""The obstacle set of one environment (or a padded batch of them).

Fields, all in the world frame:
    sphere_centers (..., S, 3), sphere_radii (..., S),
    box_centers (..., B, 3), box_half_extents (..., B, 3), box_rotations (..., B, 3, 3)
Box columns are the box axes: p_world = R @ p_local + c.
A batch over environments has a leading dim E and per-environment counts; padded entries
carry zero radius / zero extents and are masked out by ``sphere_mask`` / ``box_mask``.
Arrays are numpy or torch; ``to_torch`` / ``to_numpy`` convert without copying where possible.
"""
from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Any, Sequence

import numpy as np
import torch

from .validate import check_scene

SCENE_KEYS = ("sphere_centers", "sphere_radii", "box_centers", "box_half_extents", "box_rotations")


def _is_torch(x: Any) -> bool:
    return isinstance(x, torch.Tensor)


@dataclass
class Scene:
    sphere_centers: Any
    sphere_radii: Any
    box_centers: Any
    box_half_extents: Any
    box_rotations: Any
    sphere_count: Any = None   # (E,) for batched scenes; None means all entries are real
    box_count: Any = None

    # ------------------------------------------------------------------ structure
    @property
    def batch_shape(self) -> tuple:
        return tuple(self.sphere_radii.shape[:-1])

    @property
    def is_batched(self) -> bool:
        return len(self.batch_shape) > 0

    @property
    def n_spheres(self) -> int:
        return int(self.sphere_radii.shape[-1])

    @property
    def n_boxes(self) -> int:
        return int(self.box_half_extents.shape[-2])

    @property
    def n_obstacles(self) -> int:
        return self.n_spheres + self.n_boxes

    @property
    def is_torch(self) -> bool:
        return _is_torch(self.sphere_centers)

    def _mask(self, count, n: int):
        if count is None:
            return None
        if self.is_torch:
            idx = torch.arange(n, device=self.sphere_centers.device)
            return idx < torch.as_tensor(count, device=idx.device)[..., None]
        return np.arange(n) < np.asarray(count)[..., None]

    @property
    def sphere_mask(self):
        """(..., S) bool, True for real spheres; None when unpadded."""
        return self._mask(self.sphere_count, self.n_spheres)

    @property
    def box_mask(self):
        return self._mask(self.box_count, self.n_boxes)

    # ------------------------------------------------------------------ conversion
    def to_torch(self, dtype=torch.float64, device=None) -> "Scene":
        conv = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None:
                conv[f.name] = None
            elif f.name.endswith("_count"):
                conv[f.name] = torch.as_tensor(np.asarray(v) if not _is_torch(v) else v,
                                               dtype=torch.long, device=device)
            else:
                conv[f.name] = torch.as_tensor(v, dtype=dtype, device=device)
        return Scene(**conv)

    def to_numpy(self, dtype=np.float64) -> "Scene":
        conv = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None:
                conv[f.name] = None
                continue
            if _is_torch(v):
                v = v.detach().cpu().numpy()
            conv[f.name] = np.asarray(v, dtype=np.int64 if f.name.endswith("_count") else dtype)
        return Scene(**conv)

    def to(self, *args, **kwargs) -> "Scene":
        """torch ``.to`` on every tensor field (device / dtype); counts keep their dtype."""
        sc = self if self.is_torch else self.to_torch()
        out = {}
        for f in fields(sc):
            v = getattr(sc, f.name)
            if v is None or f.name.endswith("_count"):
                out[f.name] = v if v is None else v.to(device=kwargs.get("device", v.device)
                                                      if "device" in kwargs else v.device)
            else:
                out[f.name] = v.to(*args, **kwargs)
        return Scene(**out)

    def as_dict(self) -> dict:
        d = {k: getattr(self, k) for k in SCENE_KEYS}
        if self.sphere_count is not None:
            d["sphere_count"] = self.sphere_count
            d["box_count"] = self.box_count
        return d

    @classmethod
    def from_dict(cls, d) -> "Scene":
        """From any mapping holding the scene keys (SCENE_KEYS) (an ``np.load`` result works)."""
        missing = [k for k in SCENE_KEYS if k not in d]
        if missing:
            raise ValueError(f"scene data is missing keys {missing}")
        kw = {k: np.asarray(d[k]) if not _is_torch(d[k]) else d[k] for k in SCENE_KEYS}
        for k in ("sphere_count", "box_count"):
            kw[k] = d[k] if k in d else None
        return cls(**kw)

    def replace(self, **kw) -> "Scene":
        return replace(self, **kw)

    # ------------------------------------------------------------------ batching
    def __getitem__(self, i) -> "Scene":
        """Index the leading batch dim; padded entries are dropped for an integer index."""
        if not self.is_batched:
            raise IndexError("scene is not batched")
        kw = {k: getattr(self, k)[i] for k in SCENE_KEYS}
        if isinstance(i, (int, np.integer)) and self.sphere_count is not None:
            ns, nb = int(self.sphere_count[i]), int(self.box_count[i])
            kw = {"sphere_centers": kw["sphere_centers"][:ns], "sphere_radii": kw["sphere_radii"][:ns],
                  "box_centers": kw["box_centers"][:nb], "box_half_extents": kw["box_half_extents"][:nb],
                  "box_rotations": kw["box_rotations"][:nb]}
            return Scene(**kw)
        if self.sphere_count is not None:
            kw["sphere_count"] = self.sphere_count[i]
            kw["box_count"] = self.box_count[i]
        return Scene(**kw)

    def __len__(self) -> int:
        if not self.is_batched:
            raise TypeError("an unbatched scene has no len()")
        return self.batch_shape[0]

    @staticmethod
    def stack(scenes: Sequence["Scene"]) -> "Scene":
        """Stack unbatched scenes into one padded batch (numpy or torch, following the first)."""
        if len(scenes) == 0:
            raise ValueError("cannot stack an empty list of scenes")
        torch_out = scenes[0].is_torch
        np_scenes = [s.to_numpy() for s in scenes]
        S = max(s.n_spheres for s in np_scenes)
        B = max(s.n_boxes for s in np_scenes)
        E = len(np_scenes)
        sc, sr = np.zeros((E, S, 3)), np.zeros((E, S))
        bc, bh, br = np.zeros((E, B, 3)), np.zeros((E, B, 3)), np.tile(np.eye(3), (E, B, 1, 1))
        for e, s in enumerate(np_scenes):
            if s.is_batched:
                raise ValueError("Scene.stack takes unbatched scenes")
            sc[e, :s.n_spheres] = s.sphere_centers
            sr[e, :s.n_spheres] = s.sphere_radii
            bc[e, :s.n_boxes] = s.box_centers
            bh[e, :s.n_boxes] = s.box_half_extents
            br[e, :s.n_boxes] = s.box_rotations
        out = Scene(sc, sr, bc, bh, br,
                    sphere_count=np.array([s.n_spheres for s in np_scenes]),
                    box_count=np.array([s.n_boxes for s in np_scenes]))
        if torch_out:
            s0 = scenes[0]
            out = out.to_torch(dtype=s0.sphere_centers.dtype, device=s0.sphere_centers.device)
        return out

    def repeat(self, n: int) -> "Scene":
        """An unbatched scene repeated into a batch of n identical scenes (torch or numpy)."""
        if self.is_batched:
            raise ValueError("repeat takes an unbatched scene")
        if self.is_torch:
            rep = {k: getattr(self, k).unsqueeze(0).expand(n, *getattr(self, k).shape) for k in SCENE_KEYS}
        else:
            rep = {k: np.broadcast_to(getattr(self, k), (n,) + getattr(self, k).shape) for k in SCENE_KEYS}
        return Scene(**rep)

    # ------------------------------------------------------------------ validation
    def validate(self, atol: float = 1e-6) -> "Scene":
        """Raise ValueError naming the problem if the scene is malformed; returns self."""
        check_scene(self, atol=atol)
        return self

    def summary(self) -> dict:
        s = self.to_numpy()
        if s.is_batched:
            raise ValueError("summary takes an unbatched scene")
        vol_s = float((4 / 3) * np.pi * np.sum(s.sphere_radii ** 3))
        vol_b = float(np.sum(8 * np.prod(s.box_half_extents, axis=-1)))
        return {"spheres": s.n_spheres, "boxes": s.n_boxes,
                "sphere_radius_mean": float(s.sphere_radii.mean()) if s.n_spheres else 0.0,
                "box_half_extent_mean": float(s.box_half_extents.mean()) if s.n_boxes else 0.0,
                "obstacle_volume_sum": vol_s + vol_b,
                "volume_fraction_upper_bound": (vol_s + vol_b) / 8.0}
