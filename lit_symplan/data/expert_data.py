"""What expert data of one state space is: its pairs, its dense check, its shard keys.

One generator (``generate.py``, ``expert_runs.py``), one verifier and one DataModule serve
every space; they ask a value of ``ExpertData`` for the few things that differ:

    pairs(env, P, seed, scene)    the env's P training pairs -> start (P, D), goal (P, D)
    clearance(paths, scene)       (K, 64, D) -> (K,) dense-check clearance, < 0 exactly on collision
    shard_arrays(start, goal, paths)   the shard keys of (R, D), (R, D), (R, M, 64, D) states
    states(d)                     a loaded shard's (start, goal, paths) as full states
    fingerprint()                 what of the space's code determines the data (in the config hash)

    PointMassData ("r3", D = 3)   a point of radius rho: ``geometry.compiled.paths_min_sdf`` - rho
    PoseData      ("se3", D = 7)  the five-sphere L body at poses (x, y, z, qw, qx, qy, qz):
                                  ``geometry.pose_collision.pose_clearance``

A pose shard is a point-mass shard of the body's reference positions (``start``, ``goal``,
``paths`` (R, M, 64, 3), so any point-mass reader works) plus ``start_pose (R, 7)``,
``goal_pose (R, 7)``, ``paths_pose (R, M, 64, 7)``, ``body_offsets (5, 3)`` and
``state_space "se3"``. A shard without ``state_space`` is a point-mass shard.
A value is chosen by the data config's ``space`` key (``EXPERT_DATA[name]``).
"""
from __future__ import annotations

import numpy as np

from ..benchmark import training_pairs
from ..benchmark.rigid_problems import rigid_training_pairs
from ..constants import N_WAYPOINTS, ROBOT_RADIUS, SPACING
from ..geometry.body import L_BODY_OFFSETS
from ..geometry.compiled import paths_min_sdf, scene_arrays
from ..geometry.pose_collision import pose_clearance


class ExpertData:
    """The state-space-specific part of expert data (see module docstring)."""

    name: str = ""
    dim: int = 0
    pairs_doc: str = ""

    def pairs(self, env: int, n_pairs: int, seed: int, scene):
        """The env's first n_pairs training pairs (scene seed ``seed``) -> start (P, D), goal (P, D)."""
        raise NotImplementedError

    def clearance(self, paths: np.ndarray, scene) -> np.ndarray:
        """paths (K, 64, D) in one unbatched scene -> (K,) clearance; < 0 exactly on collision."""
        raise NotImplementedError

    def check_states(self, x: np.ndarray) -> bool:
        """Whether one planner output x is a finite (64, D) path of valid states."""
        return x.shape == (N_WAYPOINTS, self.dim) and bool(np.all(np.isfinite(x)))

    def shard_arrays(self, start, goal, paths) -> dict:
        """start (R, D), goal (R, D), paths (R, M, 64, D) -> the shard keys that hold them."""
        return {"start": start, "goal": goal, "paths": paths}

    def extra_keys(self) -> dict:
        """The shard keys beyond the point-mass layout, with their shapes (for the manifest)."""
        return {}

    def states(self, d: dict, path=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A loaded shard -> (start (R, D), goal (R, D), paths (R, M, 64, D)), checked; a
        ValueError naming ``path`` when its keys are missing or disagree."""
        return d["start"], d["goal"], d["paths"]

    def fingerprint(self) -> dict:
        return {}

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


class PointMassData(ExpertData):
    name, dim = "r3", 3
    pairs_doc = "lit_symplan.benchmark.training_pairs(env, pairs_per_env, seed=scene_seed)"

    def pairs(self, env, n_pairs, seed, scene):
        return training_pairs(env, n_pairs, seed=seed, scene=scene)

    def clearance(self, paths, scene):
        return paths_min_sdf(np.ascontiguousarray(paths, np.float64), float(SPACING),
                             *scene_arrays(scene)) - ROBOT_RADIUS


class PoseData(ExpertData):
    name, dim = "se3", 7
    pairs_doc = ("lit_symplan.benchmark.rigid_problems.rigid_training_pairs(env, pairs_per_env, "
                 "seed=scene_seed)")
    POSE_KEYS = ("start_pose", "goal_pose", "paths_pose", "body_offsets", "state_space")
    UNIT_TOL = 1e-6

    @staticmethod
    def _offsets() -> np.ndarray:
        return np.asarray(L_BODY_OFFSETS, np.float64)

    def pairs(self, env, n_pairs, seed, scene):
        return rigid_training_pairs(env, n_pairs, seed=seed, scene=scene)

    def clearance(self, paths, scene):
        return np.asarray(pose_clearance(np.ascontiguousarray(paths, np.float64), scene, SPACING,
                                         ROBOT_RADIUS, self._offsets())).reshape(len(paths))

    def check_states(self, x):
        return super().check_states(x) and bool(
            np.abs(np.linalg.norm(x[:, 3:], axis=1) - 1).max() <= self.UNIT_TOL)

    def shard_arrays(self, start, goal, paths):
        return {"start": start[..., :3], "goal": goal[..., :3], "paths": paths[..., :3],
                "start_pose": start, "goal_pose": goal, "paths_pose": paths,
                "body_offsets": self._offsets(), "state_space": np.asarray(self.name)}

    def extra_keys(self):
        return {"start_pose": "(R, 7)", "goal_pose": "(R, 7)", "paths_pose": "(R, M, 64, 7) poses "
                "(x, y, z, qw, qx, qy, qz); start/goal/paths hold their positions",
                "body_offsets": "(5, 3) body-frame sphere centres", "state_space": '() str "se3"'}

    def states(self, d, path=None):
        missing = [k for k in self.POSE_KEYS if k not in d]
        if missing:
            raise ValueError(f"shard {path} is not a pose shard: missing keys {missing}")
        X = d["paths_pose"]
        if X.shape[:-1] != d["paths"].shape[:-1] or X.shape[-1] != 7:
            raise ValueError(f"shard {path}: paths_pose {X.shape} does not match paths {d['paths'].shape}")
        if not np.array_equal(X[..., :3], d["paths"]):
            raise ValueError(f"shard {path}: paths_pose positions disagree with paths")
        unit = np.abs(np.linalg.norm(X[..., 3:], axis=-1) - 1).max(initial=0) if X.size else 0.0
        if not np.all(np.isfinite(X)) or not unit <= 1e-5:
            raise ValueError(f"shard {path}: paths_pose holds non-finite values or non-unit quaternions")
        return d["start_pose"], d["goal_pose"], X

    def fingerprint(self):
        return {"body_offsets": self._offsets().round(12).tolist()}


EXPERT_DATA: dict[str, ExpertData] = {d.name: d for d in (PointMassData(), PoseData())}


def expert_data(name: str) -> ExpertData:
    """The value for a config's ``space``; ValueError naming the known spaces otherwise."""
    if name not in EXPERT_DATA:
        raise ValueError(f"unknown state space {name!r}; known: {sorted(EXPERT_DATA)} (r3: the point "
                         "mass, se3: the rigid L body)")
    return EXPERT_DATA[name]


def shard_space(d: dict) -> ExpertData:
    """The value a loaded shard belongs to (by its ``state_space`` key; none: the point mass)."""
    return expert_data(str(np.asarray(d.get("state_space", PointMassData.name))))
