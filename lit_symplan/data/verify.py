"""``generate --verify DIR``: recheck every stored path of a dataset from the files alone.

For every shard ``env_XXXX.npz`` under DIR (those the manifest lists, plus any others):

* it loads (``load_shard``: a corrupt or truncated file is reported by name), its env_index
  matches its name, and its sha256 / config hash match the manifest;
* the manifest exists and records it as finished: a shard it does not vouch for is a problem
  (``generate`` regenerates such an env and compares before it records it);
* its scene equals the one its space builds (``ExpertData.scene(env, config.scene)``:
  ``make_scene``, or the arm's tabletop; float64, exactly);
* every path p of row r has |p_0 - start_r|_inf, |p_63 - goal_r|_inf <= ENDPOINT_ATOL (full
  states: poses for a pose shard);
* every path is free by its space's dense check (``ExpertData.clearance``: the point at
  rho, the five body spheres, or the arm's sphere cover (inside its joint limits), along the
  path resampled at 0.01), padding repeats included.

The report counts shards, paths, failures; ``ok`` is False when any check fails.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..constants import ROBOT_RADIUS, SPACING
from ..geometry.scene import SCENE_KEYS
from .expert_data import PointMassData, expert_data, shard_space
from .expert_runs import ENDPOINT_ATOL
from .generate import GENERATED_KEYS
from .manifest import read_manifest, sha256_file
from .shards import load_shard, shard_name, shard_scene

_SHARD_RE = re.compile(r"^env_(\d{4,})\.npz$")


@dataclass
class VerifyReport:
    root: Path
    shards_checked: int = 0
    paths_checked: int = 0
    paths_colliding: int = 0
    paths_bad_endpoints: int = 0
    missing: list[int] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)      # one line each, naming the file
    min_clearance: float = float("inf")

    @property
    def ok(self) -> bool:
        return not self.problems

    def table(self) -> str:
        lines = [f"verified {self.root}: {self.shards_checked} shards, {self.paths_checked} paths "
                 f"(dense check at spacing {SPACING}, rho {ROBOT_RADIUS})",
                 f"  colliding paths:      {self.paths_colliding}",
                 f"  bad endpoints:        {self.paths_bad_endpoints}",
                 f"  min clearance:        {self.min_clearance:.3g}" if self.paths_checked else
                 "  min clearance:        n/a",
                 f"  missing shards:       {len(self.missing)}"
                 + (f" (envs {self.missing[:10]}...)" if self.missing else "")]
        lines += [f"  PROBLEM: {p}" for p in self.problems[:50]]
        if len(self.problems) > 50:
            lines.append(f"  ... and {len(self.problems) - 50} more problems")
        if not self.ok:
            lines.append(f"FAILED: {len(self.problems)} problem(s)")
        else:
            lines.append("OK" + (f" (dataset incomplete: {len(self.missing)} shards not generated yet; "
                                 f"rerun generate to finish)" if self.missing else ""))
        return "\n".join(lines)


def _check_shard(path: Path, env: int, man: dict | None, rep: VerifyReport) -> None:
    try:
        d = load_shard(path)
    except ValueError as exc:
        rep.problems.append(str(exc))
        return
    rep.shards_checked += 1
    if int(d["env_index"]) != env:
        rep.problems.append(f"shard {path} holds env_index {int(d['env_index'])}, not {env}")
    missing = [k for k in GENERATED_KEYS if k not in d]
    if missing:
        rep.problems.append(f"shard {path} lacks the generator's keys {missing}")
    if man is not None:
        entry = man["envs"].get(str(env))
        if entry is None or not entry.get("sha256"):
            rep.problems.append(f"shard {path} is not a finished environment of the manifest (no sha256 "
                                "to check it against): rerun generate, which regenerates and compares it")
        elif sha256_file(path) != entry["sha256"]:
            rep.problems.append(f"shard {path} does not match the sha256 in the manifest (modified after "
                                "writing)")
        if "config_hash" in d and str(d["config_hash"]) != man["config_hash"]:
            rep.problems.append(f"shard {path} has config hash {d['config_hash']}, manifest "
                                f"{man['config_hash']}")
        try:
            data = expert_data(man.get("state_space", PointMassData.name))
        except ValueError as exc:
            rep.problems.append(f"manifest of {path.parent}: {exc}")
        else:
            ref = data.scene(env, man["config"]["scene"])
            if not all(np.array_equal(getattr(ref, k), d[k]) for k in SCENE_KEYS):
                rep.problems.append(f"shard {path} holds a scene that differs from its {data.name} "
                                    f"benchmark scene of env {env}")
    try:
        space = shard_space(d)
        start, goal, paths = space.states(d, path)                         # (R,D), (R,D), (R,M,64,D)
    except ValueError as exc:
        rep.problems.append(f"shard {path}: {exc}")
        return
    if man is not None and space.name != man.get("state_space", "r3"):
        rep.problems.append(f"shard {path} holds {space.name} data in a {man.get('state_space', 'r3')} "
                            "dataset")
    R, M = paths.shape[:2]
    n = R * M
    rep.paths_checked += n
    if n == 0:
        return
    bad_end = (np.abs(paths[:, :, 0] - start[:, None]).max(-1) > ENDPOINT_ATOL) | \
              (np.abs(paths[:, :, -1] - goal[:, None]).max(-1) > ENDPOINT_ATOL)
    rep.paths_bad_endpoints += int(bad_end.sum())
    if bad_end.any():
        r, m = map(int, np.argwhere(bad_end)[0])
        rep.problems.append(f"shard {path}: {int(bad_end.sum())} paths do not join their row's start and "
                            "goal "
                            f"(first: row {r}, path {m})")
    clear = space.clearance(paths.reshape(n, *paths.shape[2:]), shard_scene(d)).reshape(R, M)
    rep.min_clearance = min(rep.min_clearance, float(clear.min()))
    hit = clear < 0
    rep.paths_colliding += int(hit.sum())
    if hit.any():
        r, m = map(int, np.argwhere(hit)[0])
        rep.problems.append(f"shard {path}: {int(hit.sum())} paths collide (first: row {r}, path {m}, "
                            f"clearance {clear[r, m]:.4g})")


def verify_dataset(root, progress: bool = False) -> VerifyReport:
    """Recheck every shard under root (see module docstring) -> VerifyReport."""
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"dataset directory {root} does not exist")
    man = read_manifest(root)
    on_disk = {int(m.group(1)): p for p in root.iterdir() if (m := _SHARD_RE.match(p.name)) and p.is_file()}
    listed = [e for v in man["splits"].values() for e in v] if man else []
    rep = VerifyReport(root)
    if man is None:
        rep.problems.append(f"{root} has no manifest.json: no shard can be checked against the sha256 "
                            "generate recorded (rerun generate with the dataset's config)")
    rep.missing = [e for e in listed if e not in on_disk]
    envs = sorted(on_disk)
    if not envs:
        rep.problems.append(f"{root} holds no env_XXXX.npz shards")
        return rep
    from tqdm.auto import tqdm
    for env in tqdm(envs, desc="verify", unit="shard", disable=not progress):
        _check_shard(root / shard_name(env), env, man, rep)
    return rep
