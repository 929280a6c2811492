"""What expert data of one state space is: its scenes, its pairs, its dense check, its shard keys.

One generator (``generate.py``, ``expert_runs.py``), one verifier and one DataModule serve
every space; they ask a value of ``ExpertData`` for the few things that differ:

    scene(env, scene_cfg)         the scene env's data is planned in (the config's ``scene`` keys)
    scene_defaults(), check_scene(scene_cfg)   the space's layout when a config names none, and
                                  a one-line ValueError for a layout its scenes cannot be built in
    pairs(env, P, seed, scene)    the env's P training pairs -> start (P, D), goal (P, D)
    clearance(paths, scene)       (K, 64, D) -> (K,) dense-check clearance, < 0 exactly on collision
    check_states(x)               whether one planner output is a (64, D) path of valid states
    shard_arrays(start, goal, paths)   the shard keys of (R, D), (R, D), (R, M, 64, D) states
    states(d)                     a loaded shard's (start, goal, paths) as full states, checked
    fingerprint()                 what of the space's code determines the data (in the config hash)

    PointMassData ("r3", D = 3)   a point of radius rho on the PointMass3D scenes
                                  (``benchmark.make_scene``): ``geometry.compiled.paths_min_sdf`` - rho
    PoseData      ("se3", D = 7)  the five-sphere L body at poses (x, y, z, qw, qx, qy, qz), same
                                  scenes: ``geometry.pose_collision.pose_clearance``
    ArmData       ("panda", D = 7)  the Franka Panda's joint angles (rad) on the PandaTabletop
                                  scenes (``benchmark.tabletop``): ``geometry.arm_collision.arm_clearance``
                                  (the sphere cover against the scene and itself; outside the
                                  joint limits is negative)

A pose shard is a point-mass shard of the body's reference positions (``start``, ``goal``,
``paths`` (R, M, 64, 3), so any point-mass reader works) plus ``start_pose (R, 7)``,
``goal_pose (R, 7)``, ``paths_pose (R, M, 64, 7)``, ``body_offsets (5, 3)`` and
``state_space "se3"``. An arm shard holds the joint angles themselves in ``start (R, 7)``,
``goal (R, 7)``, ``paths (R, M, 64, 7)`` (a joint configuration has no position a point-mass
reader could use) and ``state_space "panda"``. A shard without ``state_space`` is a point-mass
shard. A value is chosen by the data config's ``space`` key (``EXPERT_DATA[name]``); the arm's
needs the ``arm`` extra only when it is used (its geometry is imported then).
"""
from __future__ import annotations

import functools
import hashlib
import json

import numpy as np

from ..benchmark import GENERATOR_VERSION, make_scene, tabletop, training_pairs
from ..benchmark.rigid_problems import rigid_training_pairs
from ..constants import N_BOXES, N_SPHERES, N_WAYPOINTS, ROBOT_RADIUS, SPACING
from ..geometry.body import L_BODY_OFFSETS
from ..geometry.compiled import paths_min_sdf, scene_arrays
from ..geometry.pose_collision import pose_clearance

SCENE_KEYS = ("n_spheres", "n_boxes", "seed", "size_scale")       # a data config's ``scene`` keys
SCENE_DEFAULTS = {"n_spheres": N_SPHERES, "n_boxes": N_BOXES, "seed": 0, "size_scale": 1.0}   # PointMass3D


class ExpertData:
    """The state-space-specific part of expert data (see module docstring)."""

    name: str = ""
    dim: int = 0
    pairs_doc: str = ""
    scene_doc: str = "lit_symplan.benchmark.make_scene(env, **config.scene)"
    generator_version: str = GENERATOR_VERSION          # the scenes' generator (in the manifest)

    def scene_defaults(self) -> dict:
        """The ``scene`` keys of a config that names none (the space's benchmark layout)."""
        return dict(SCENE_DEFAULTS)

    def check_scene(self, scene_cfg: dict) -> None:
        """A one-line ValueError for a ``scene`` layout this space's scenes cannot be built in."""

    def scene(self, env: int, scene_cfg: dict):
        """The scene environment ``env``'s data is planned in (numpy, world frame)."""
        return make_scene(env, n_spheres=scene_cfg["n_spheres"], n_boxes=scene_cfg["n_boxes"],
                          seed=scene_cfg["seed"], size_scale=scene_cfg["size_scale"])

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

    def pairs(self, env, n_pairs, seed, scene, directions: int | None = None):
        """``directions`` k: the env's pairs along k axes of its own (``benchmark.directions``)."""
        if directions is None:
            return training_pairs(env, n_pairs, seed=seed, scene=scene)
        from ..benchmark.directions import few_direction_pairs
        from ..benchmark.problems import POINT_PAIRS
        return few_direction_pairs(env, n_pairs, seed, scene, directions, POINT_PAIRS.training)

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


class ArmData(ExpertData):
    """The Panda in joint space (``geometry.spaces.ArmJoints``) on the PandaTabletop scenes.

    ``scene`` keys mean what ``benchmark.tabletop.make_tabletop_scene`` takes: ``n_spheres``
    floating spheres and ``n_boxes`` boxes on the table (the table itself is always box 0 and not
    counted), ``seed``, ``size_scale``; a config without ``scene`` plans on the calibrated
    layout (``ARM_SPHERES``, ``ARM_BOXES``). A ``size_scale`` at which the largest obstacle the
    law draws cannot keep ``BASE_KEEPOUT`` from the base axis inside ``REACH_RANGE`` is refused
    (the generator would redraw its centre forever).
    """

    name, dim = "panda", 7
    pairs_doc = ("lit_symplan.benchmark.arm_problems.arm_training_pairs(env, pairs_per_env, "
                 "seed=scene_seed)")
    scene_doc = "lit_symplan.benchmark.tabletop.make_tabletop_scene(env, **config.scene)"
    generator_version = tabletop.GENERATOR_VERSION

    def scene_defaults(self):
        return {"n_spheres": tabletop.ARM_SPHERES, "n_boxes": tabletop.ARM_BOXES, "seed": 0,
                "size_scale": 1.0}

    @staticmethod
    def max_size_scale() -> float:
        """The largest ``size_scale`` whose largest obstacle still fits outside the base keep-out."""
        extent = max(tabletop.SPHERE_RADIUS_RANGE[1], float(np.hypot(*[tabletop.BOX_HALF_RANGE[1]] * 2)))
        return (tabletop.REACH_RANGE[1] - tabletop.BASE_KEEPOUT) / extent

    def check_scene(self, scene_cfg):
        s, top = float(scene_cfg["size_scale"]), self.max_size_scale()
        if s > top:
            raise ValueError(f"scene.size_scale {s:g} is more than the Panda's tabletop can place: its "
                             f"obstacles must keep {tabletop.BASE_KEEPOUT} m from the base axis with centres "
                             f"at most {tabletop.REACH_RANGE[1]} m from it (size_scale <= {top:.3g})")

    def scene(self, env, scene_cfg):
        from ..benchmark.streams import scene_for
        return scene_for(self.name, env, seed=scene_cfg["seed"], n_spheres=scene_cfg["n_spheres"],
                         n_boxes=scene_cfg["n_boxes"], size_scale=scene_cfg["size_scale"])

    def pairs(self, env, n_pairs, seed, scene):
        from ..benchmark.streams import training_pairs_for
        return training_pairs_for(self.name, env, n_pairs, seed, scene=scene)

    def clearance(self, paths, scene):
        from ..geometry.arm_collision import arm_clearance  # the arm extra, when used
        return np.asarray(arm_clearance(np.ascontiguousarray(paths, np.float64), scene)).reshape(len(paths))

    def check_states(self, x):
        if not super().check_states(x):
            return False
        from ..geometry.panda import panda
        m = panda()
        return bool(np.all(x >= m.lower) and np.all(x <= m.upper))

    def shard_arrays(self, start, goal, paths):
        return {"start": start, "goal": goal, "paths": paths, "state_space": np.asarray(self.name)}

    def extra_keys(self):
        return {"state_space": '() str "panda": start (R, 7), goal (R, 7) and paths (R, M, 64, 7) hold '
                               "the Panda's joint angles (rad), inside the URDF's joint limits"}

    def states(self, d, path=None):
        found = str(np.asarray(d["state_space"])) if "state_space" in d else None
        if found != self.name:
            what = "point-mass positions (no state_space key)" if found is None else f"{found!r} states"
            raise ValueError(f"shard {path} is not a Panda joint shard: it holds {what}")
        S, G, X = d["start"], d["goal"], d["paths"]
        R = S.shape[0]
        if S.shape != (R, 7) or G.shape != (R, 7) or X.ndim != 4 or X.shape[0] != R or X.shape[2:] != (
                N_WAYPOINTS, 7):
            raise ValueError(f"shard {path}: start {S.shape}, goal {G.shape}, paths {X.shape} are not "
                             f"(R, 7), (R, 7), (R, M, {N_WAYPOINTS}, 7) joint states")
        from ..geometry.panda import panda
        for key, x in (("start", S), ("goal", G), ("paths", X)):
            panda().check(f"shard {path}: {key}", x, atol=0.0)       # finite and inside the joint limits
        return S, G, X

    def fingerprint(self):
        return {"panda": _arm_fingerprint()}


@functools.cache
def _arm_fingerprint() -> dict:
    """What of the arm's code the data depends on: the URDF (kinematics and joint limits), the
    fitted sphere cover (centres, radii, frames, checked self pairs, rounded to 1e-9 m, hashed),
    the link 5 / wrist table (the file's sha256), the held finger opening, the scenes' generator
    and the pairs' separation."""
    from ..benchmark.arm_problems import MIN_JOINT_SEPARATION
    from ..geometry.panda import FINGER_OPENING, panda, urdf_path
    from ..geometry.panda_spheres import panda_spheres
    from ..geometry.wrist_table import wrist_table
    from .shards import sha256_file
    m, s = panda(), panda_spheres()
    cover = {"frame": s.frame.tolist(), "centre": s.centre.round(9).tolist(),
             "radius": s.radius.round(9).tolist(), "moving": s.moving.tolist(),
             "self_pairs": np.asarray(s.self_pairs).tolist()}
    digest = hashlib.sha256(json.dumps(cover, sort_keys=True).encode()).hexdigest()[:16]
    return {"urdf_sha256": sha256_file(urdf_path())[:16], "sphere_cover": digest, "spheres": int(s.n),
            "wrist_table": wrist_table().sha256[:16],
            "joint_lower": m.lower.round(12).tolist(), "joint_upper": m.upper.round(12).tolist(),
            "finger_opening": FINGER_OPENING, "scenes": tabletop.GENERATOR_VERSION,
            "min_joint_separation": MIN_JOINT_SEPARATION}


EXPERT_DATA: dict[str, ExpertData] = {d.name: d for d in (PointMassData(), PoseData(), ArmData())}


def expert_data(name: str) -> ExpertData:
    """The value for a config's ``space``; ValueError naming the known spaces otherwise."""
    if name not in EXPERT_DATA:
        raise ValueError(f"unknown state space {name!r}; known: {sorted(EXPERT_DATA)} (r3: the point "
                         "mass, se3: the rigid L body, panda: the Franka Panda in joint space)")
    return EXPERT_DATA[name]


def shard_space(d: dict) -> ExpertData:
    """The value a loaded shard belongs to (by its ``state_space`` key; none: the point mass)."""
    return expert_data(str(np.asarray(d.get("state_space", PointMassData.name))))
