"""``DIR/manifest.json``: what a dataset directory holds, rewritten atomically as shards finish.

Top-level keys::

    format              "lit_symplan-expert-v1"
    state_space         "r3" (point mass), "se3" (poses) or "panda" (arm joints), the config's ``space``
    generator_version   the scenes' generator (``ExpertData.generator_version``:
                        lit_symplan.benchmark.GENERATOR_VERSION, the arm's tabletop one)
    config, config_hash the full config and the hash of the keys that determine the data
    seeds               how every random draw is seeded (planner, scenes, pairs)
    layout              the shard layout (rows, reversals, padding), see ``layout()``
    splits              {name: [env, ...]}
    chunks              {"7/2": sha256} of finished chunks of unfinished envs (what a resume may reuse)
    envs                {"7": {split, shard, sha256, rows, paths_stored (R x M, padding included),
                               paths_valid (sum of n_valid), pairs_kept, pairs_dropped, runs,
                               runs_ok, runs_failed, failures {reason: count}, seconds}}
    counts              totals over finished envs, plus envs_total / envs_done
    wall_seconds        wall time summed over every (resumed) run
    complete            true once every env of every split has its shard

``load_dataset_index(root)`` is the reader others should use.
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

from .. import __version__
from .config import GenerateConfig
from .expert_runs import PAIR_STREAM
from .shards import atomic_write_json, sha256_file, shard_name  # noqa: F401 - sha256_file re-exported

FORMAT = "lit_symplan-expert-v1"
MANIFEST = "manifest.json"


def layout(cfg: GenerateConfig) -> dict:
    return {
        "rows_per_pair": cfg.rows_per_pair,
        "paths_per_row": cfg.runs_per_pair,
        "paths_per_pair": cfg.paths_per_pair,
        "reversals": cfg.reversals,
        "row_order": ("rows 2k, 2k+1 are one kept pair: 2k runs start->goal, 2k+1 is the same runs "
                      "time-reversed stored as the pair (goal, start)") if cfg.reversals else
                     "row k is one kept pair, paths start->goal",
        "every_row": "paths[r, j, 0] == start[r] and paths[r, j, -1] == goal[r] for every j",
        "padding": "paths[r, :n_valid[r]] are distinct successful runs; paths[r, j >= n_valid[r]] "
                   "repeat paths[r, j mod n_valid[r]]",
        "dropped_pairs": f"pairs with fewer than min_valid_runs={cfg.min_valid_runs} valid runs are "
                         "dropped, counted in envs[e].pairs_dropped and listed in the shard's dropped_pairs",
        "extra_keys": {"n_valid": "(R,) int64", "pair_index": "(R,) int64, index into training_pairs(env, P)",
                       "reversed": "(R,) bool", "dropped_pairs": "(D,) int64", "config_hash": "() str",
                       "stats": "() str, JSON", **cfg.expert_data.extra_keys()},
    }


def seeds(cfg: GenerateConfig) -> dict:
    return {
        "seed": cfg.seed,
        "scene_seed": cfg.scene["seed"],
        "planner_rng": f"numpy.random.default_rng([seed, env, pair, {PAIR_STREAM}]), one per pair, "
                       "shared by that pair's runs in order",
        "pairs": cfg.expert_data.pairs_doc,
        "scene": cfg.expert_data.scene_doc,
    }


def new_manifest(cfg: GenerateConfig) -> dict:
    return {"format": FORMAT, "state_space": cfg.space,
            "generator_version": cfg.expert_data.generator_version, "lit_symplan_version": __version__,
            "config": cfg.as_dict(), "config_hash": cfg.config_hash(),
            "seeds": seeds(cfg),
            "layout": layout(cfg), "splits": {k: list(v) for k, v in cfg.splits.items()},
            "envs": {}, "chunks": {}, "counts": {}, "wall_seconds": 0.0, "complete": False}


def refresh_counts(man: dict) -> dict:
    envs = man["envs"].values()
    total = sum(len(v) for v in man["splits"].values())
    c = {k: sum(e[k] for e in envs) for k in ("rows", "pairs_kept", "pairs_dropped", "runs", "runs_ok",
                                                "runs_failed", "paths_stored", "paths_valid")}
    c.update(envs_total=total, envs_done=len(man["envs"]))
    man["counts"] = c
    man["complete"] = len(man["envs"]) == total
    man["updated"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    return man


def write_manifest(root, man: dict) -> None:
    atomic_write_json(Path(root) / MANIFEST, refresh_counts(man))


def read_manifest(root) -> dict | None:
    p = Path(root) / MANIFEST
    if not p.exists():
        return None
    try:
        man = json.loads(p.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"manifest {p} is not valid JSON ({exc})") from None
    for k in ("format", "config_hash", "splits", "envs", "layout"):
        if k not in man:
            raise ValueError(f"manifest {p} has no {k!r} key: not a lit_symplan expert dataset")
    return man


@dataclass
class DatasetIndex:
    """A dataset directory as others see it: manifest plus the shards that exist."""
    root: Path
    manifest: dict
    shards: dict[int, Path]          # env -> shard path, finished envs only

    @property
    def splits(self) -> dict[str, list[int]]:
        return {k: list(v) for k, v in self.manifest["splits"].items()}

    @property
    def layout(self) -> dict:
        return self.manifest["layout"]

    @property
    def complete(self) -> bool:
        return bool(self.manifest.get("complete"))

    def envs(self, split: str | None = None) -> list[int]:
        """Finished envs (those with a shard), of one split or all, in split order."""
        if split is not None and split not in self.manifest["splits"]:
            raise ValueError(f"dataset {self.root} has no split {split!r}; splits: {list(self.splits)}")
        names = [split] if split else list(self.splits)
        return [e for n in names for e in self.splits[n] if e in self.shards]

    def missing(self) -> list[int]:
        return [e for v in self.splits.values() for e in v if e not in self.shards]


def load_dataset_index(root) -> DatasetIndex:
    """Read ``root/manifest.json`` and list the shards it records that exist on disk.

    Raises FileNotFoundError when root or its manifest is absent. Shards are not opened
    (use ``shards.load_shard`` or ``verify_dataset`` for that).
    """
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"dataset directory {root} does not exist")
    man = read_manifest(root)
    if man is None:
        raise FileNotFoundError(f"{root} has no {MANIFEST} (generate it with `python -m lit_symplan "
                                "generate`)")
    shards = {}
    for e in (e for v in man["splits"].values() for e in v):
        p = root / shard_name(e)
        if str(e) in man["envs"] and p.exists():
            shards[int(e)] = p
    return DatasetIndex(root, man, shards)
