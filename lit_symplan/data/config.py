"""The expert-dataset generation config: one YAML under ``configs/data/``, validated up front.

Keys (everything else is an error naming the unknown key)::

    space: r3                    # r3: the point mass; se3: the rigid L body (pose shards); panda:
                                 # the Franka Panda's joint angles on the tabletop (arm shards), see
                                 # data.expert_data; the planner plans in that space (RigidExpert,
                                 # ArmExpert)
    seed: 0                      # planner randomness: pair p of env e uses rng(seed, e, p)
    splits:                      # split name -> environment range ('0-249' or a list of ints);
                                 # held-out envs 250..299 only in a split named 'heldout'
      train: "0-59"
      val: "240-243"
    pairs_per_env: 200           # start-goal pairs per environment (benchmark.training_pairs)
    runs_per_pair: 5             # expert runs per pair
    reversals: true              # also store every run reversed, as the pair (g, s)
    min_valid_runs: 1            # a pair with fewer successful runs is dropped (and counted)
    chunk_pairs: 25              # pairs per unit of work / per resumable partial file
    planner:                     # registry name, or {class_path: ..., init_args: {...}}
      class_path: lit_symplan.planners.Expert
      init_args:                 # nested {class_path, init_args} values are instantiated too
        rrt: {class_path: lit_symplan.planners.RRTConnect, init_args: {max_iterations: 100000}}
    directions: null             # r3 only: null = the benchmark's pairs (every direction); k = each env's
                                 # pairs lie along k axes of its own (benchmark.directions)
    scene: {n_spheres: 20, n_boxes: 20, seed: 0, size_scale: 1.0}   # the space's scenes (ExpertData.scene):
                                 # benchmark.make_scene; panda: make_tabletop_scene (n_boxes on the
                                 # table, the table besides; default 35 spheres, 6 boxes)
    out: data/cpu                # default output dir (CLI --out overrides)
    workers: null                # local processes; null = all cores (CLI --workers overrides)
    backend: local               # local | ray (CLI --backend overrides)
    ray_address: null            # ray.init(address=...); null starts a local Ray

Only ``space, seed, splits, pairs_per_env, runs_per_pair, reversals, min_valid_runs, planner,
scene, directions`` determine the data; their canonical JSON (with the space's ``fingerprint``, e.g.
the body's sphere offsets; ``space`` is left out when it is r3, ``directions`` when null) hashes
to ``config_hash``, stored in every shard so a rerun never mixes shards of two configs.
``chunk_pairs`` and the execution keys do not change a single byte of the output (per-pair
seeding), which the tests check.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..benchmark import parse_env_range
from ..class_paths import check_class_paths, import_class
from ..constants import HELDOUT_ENVS, N_ENVS
from .expert_data import EXPERT_DATA, SCENE_DEFAULTS, ExpertData, PointMassData, expert_data

HELDOUT_SPLIT = "heldout"   # the one split that may (and must only) hold environments 250..299

BACKENDS = ("local", "ray")
DATA_KEYS = ("space", "seed", "splits", "pairs_per_env", "runs_per_pair", "reversals", "min_valid_runs",
             "planner", "scene", "directions")


@dataclass
class GenerateConfig:
    splits: dict[str, list[int]]
    planner: dict[str, Any]                  # normalised to {class_path|name, init_args}
    pairs_per_env: int = 600
    runs_per_pair: int = 15
    reversals: bool = True
    min_valid_runs: int = 1
    seed: int = 0
    chunk_pairs: int = 25
    scene: dict[str, Any] = field(default_factory=lambda: dict(SCENE_DEFAULTS))
    out: str | None = None
    workers: int | None = None             # None: os.cpu_count()
    backend: str = "local"
    ray_address: str | None = None
    space: str = "r3"
    directions: int | None = None            # r3 only: start-goal axes per environment (None: all)

    # ---------------------------------------------------------------- derived
    @property
    def envs(self) -> list[int]:
        """All environments, in split order then range order (the order work is scheduled)."""
        return [e for envs in self.splits.values() for e in envs]

    @property
    def split_of(self) -> dict[int, str]:
        return {e: name for name, envs in self.splits.items() for e in envs}

    @property
    def rows_per_pair(self) -> int:
        return 2 if self.reversals else 1

    @property
    def paths_per_pair(self) -> int:
        """Stored paths per start-goal pair, time reversals included (the paper's 30)."""
        return self.rows_per_pair * self.runs_per_pair

    @property
    def n_chunks(self) -> int:
        return -(-self.pairs_per_env // self.chunk_pairs)

    def chunk_range(self, chunk: int) -> range:
        lo = chunk * self.chunk_pairs
        return range(lo, min(lo + self.chunk_pairs, self.pairs_per_env))

    @property
    def expert_data(self) -> ExpertData:
        """What differs between the spaces' data (pairs, dense check, shard keys)."""
        return expert_data(self.space)

    def data_dict(self) -> dict:
        """The keys that determine the data (JSON-safe); ``space`` only when it is not r3, so
        point-mass datasets keep the hash they were generated with."""
        d = dataclasses.asdict(self)
        return {k: d[k] for k in DATA_KEYS
                if (k != "space" or d[k] != PointMassData.name) and (k != "directions" or d[k] is not None)}

    def config_hash(self) -> str:
        blob = json.dumps(self.data_dict() | self.expert_data.fingerprint(), sort_keys=True,
                          separators=(",", ":"))
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    # ---------------------------------------------------------------- parsing
    @classmethod
    def from_dict(cls, raw: dict, source: str = "config") -> "GenerateConfig":
        """Validate a raw mapping (e.g. parsed YAML); ValueError names the bad key and value."""
        if not isinstance(raw, dict):
            raise ValueError(f"{source}: expected a mapping of keys, got {type(raw).__name__}")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(raw) - known)
        if unknown:
            hint = ("; a rigid preset names its envs under splits: {train: '0-29'} and its expert as "
                    "planner: {class_path: lit_symplan.planners.rigid_expert.RigidExpert, init_args: ...}"
                    if {"envs", "expert"} & set(unknown) else "")
            raise ValueError(f"{source}: unknown key(s) {unknown}; known keys: {sorted(known)}{hint}")
        for req in ("splits", "planner"):
            if req not in raw:
                raise ValueError(f"{source}: missing required key {req!r}")
        kw: dict[str, Any] = {}
        kw["splits"] = _parse_splits(raw["splits"], source)
        kw["planner"] = _parse_planner(raw["planner"], source)
        for k, lo in (("pairs_per_env", 1), ("runs_per_pair", 1), ("min_valid_runs", 1),
                      ("chunk_pairs", 1), ("workers", 1), ("seed", 0)):
            if k in raw and not (k == "workers" and raw[k] is None):
                kw[k] = _int(raw[k], k, lo, source)
        if "reversals" in raw:
            if not isinstance(raw["reversals"], bool):
                raise ValueError(f"{source}: 'reversals' must be true or false, got {raw['reversals']!r}")
            kw["reversals"] = raw["reversals"]
        if "space" in raw:
            if not isinstance(raw["space"], str):
                raise ValueError(f"{source}: 'space' must be one of {sorted(EXPERT_DATA)}, got "
                                 f"{raw['space']!r}")
            try:
                expert_data(raw["space"])
            except ValueError as exc:
                raise ValueError(f"{source}: {exc}") from None
            kw["space"] = raw["space"]
        data = expert_data(kw.get("space", PointMassData.name))
        if raw.get("directions") is not None:
            if data.name != PointMassData.name:
                raise ValueError(f"{source}: 'directions' is for the point mass (space r3), "
                                 f"not {data.name!r}")
            kw["directions"] = _int(raw["directions"], "directions", 1, source)
        kw["scene"] = _parse_scene(raw.get("scene", {}), source, data.scene_defaults())
        try:
            data.check_scene(kw["scene"])
        except ValueError as exc:
            raise ValueError(f"{source}: {exc}") from None
        if "backend" in raw:
            kw["backend"] = _backend(raw["backend"], source)
        for k in ("out", "ray_address"):
            if k in raw and raw[k] is not None:
                if not isinstance(raw[k], str) or not raw[k]:
                    raise ValueError(f"{source}: {k!r} must be a non-empty string, got {raw[k]!r}")
                kw[k] = raw[k]
        cfg = cls(**kw)
        if cfg.min_valid_runs > cfg.runs_per_pair:
            raise ValueError(f"{source}: 'min_valid_runs' ({cfg.min_valid_runs}) exceeds "
                             f"'runs_per_pair' ({cfg.runs_per_pair})")
        return cfg

    def override(self, **changes) -> "GenerateConfig":
        """A copy with execution keys (out, workers, backend, ray_address) changed and validated."""
        d = self.as_dict()
        d.update({k: v for k, v in changes.items() if v is not None})
        return GenerateConfig.from_dict(d, source="override")


def read_mapping(path, allowed=None, required=(), what: str = "config") -> dict:
    """A YAML file holding a mapping (of the ``allowed`` keys, if given); FileNotFoundError or a
    one-line ValueError naming the file."""
    import yaml

    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{what} file {p} does not exist")
    try:
        raw = yaml.safe_load(p.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ValueError(f"{what} {p} is not valid YAML: {str(exc).splitlines()[0]}") from None
    if not isinstance(raw, dict):
        raise ValueError(f"{what} {p} must be a mapping of keys, got {type(raw).__name__}")
    unknown = set(raw) - set(allowed if allowed is not None else raw)
    if unknown:
        raise ValueError(f"{what} {p}: unknown keys {sorted(unknown)} (allowed: {sorted(allowed)})")
    missing = [k for k in required if k not in raw]
    if missing:
        raise ValueError(f"{what} {p}: missing key {missing[0]!r}")
    return raw


def load_config(path) -> GenerateConfig:
    """Read and validate a YAML config file."""
    return GenerateConfig.from_dict(read_mapping(path), source=f"config {path}")


# -------------------------------------------------------------------- planner
def build_planner(spec: dict):
    """Instantiate a planner from a normalised spec (registry name or class_path + init_args).

    Every class_path (the planner's and any nested in init_args) must name a class defined in
    lit_symplan (``class_paths``), checked before anything is imported; the result must have ``plan``.
    """
    check_class_paths(spec, "planner")
    init_args = {k: _instantiate_nested(v) for k, v in dict(spec.get("init_args") or {}).items()}
    if "name" in spec:
        from ..planners import PLANNERS

        if spec["name"] not in PLANNERS:
            raise ValueError(f"unknown planner {spec['name']!r}; registered: {sorted(PLANNERS)}")
        factory = PLANNERS[spec["name"]]
    else:
        factory = _import_class(spec["class_path"])
    try:
        planner = factory(**init_args)
    except TypeError as exc:
        raise ValueError(f"planner {spec.get('name') or spec['class_path']}: bad init_args "
                         f"{init_args}: {exc}") from None
    if not callable(getattr(planner, "plan", None)):
        raise ValueError(f"planner {spec.get('name') or spec['class_path']} has no plan() method")
    return planner


def _instantiate_nested(v):
    """An init_args value {class_path, init_args} (e.g. the expert's ``rrt``) becomes an instance."""
    if isinstance(v, dict) and "class_path" in v and set(v) <= {"class_path", "init_args"}:
        cls = _import_class(v["class_path"])
        args = {k: _instantiate_nested(x) for k, x in dict(v.get("init_args") or {}).items()}
        try:
            return cls(**args)
        except TypeError as exc:
            raise ValueError(f"{v['class_path']}: bad init_args {args}: {exc}") from None
    return v


def _import_class(class_path: str):
    """The planner class a class_path names, only if it is defined in lit_symplan (or a prefix
    the user trusts, ``class_paths.TRUST_ENV``): checked before its module is imported."""
    if not isinstance(class_path, str) or "." not in class_path:
        raise ValueError(f"planner class_path {class_path!r} must be 'package.module.Class'")
    return import_class(class_path, "planner", "class_path")


# -------------------------------------------------------------------- helpers
def _int(v, key, lo, source) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise ValueError(f"{source}: {key!r} must be an integer, got {v!r}")
    if v < lo:
        raise ValueError(f"{source}: {key!r} must be >= {lo}, got {v}")
    return int(v)


def _backend(v, source) -> str:
    if v not in BACKENDS:
        raise ValueError(f"{source}: 'backend' must be one of {list(BACKENDS)}, got {v!r}")
    return v


def _parse_splits(raw, source) -> dict[str, list[int]]:
    if not isinstance(raw, dict) or not raw:
        raise ValueError(f"{source}: 'splits' must map split names to env ranges, got {raw!r}")
    out: dict[str, list[int]] = {}
    seen: dict[int, str] = {}
    for name, spec in raw.items():
        if not isinstance(name, str) or not name.isidentifier():
            raise ValueError(f"{source}: split name {name!r} must be an identifier such as 'train'")
        if isinstance(spec, list):
            if not spec or not all(isinstance(e, int) and not isinstance(e, bool) for e in spec):
                raise ValueError(f"{source}: splits.{name} must be a non-empty list of ints, got {spec!r}")
            envs = [int(e) for e in spec]
        elif isinstance(spec, (str, int)) and not isinstance(spec, bool):
            try:
                envs = parse_env_range(str(spec))
            except ValueError as exc:
                raise ValueError(f"{source}: splits.{name} is a bad env range {spec!r}: "
                                 f"{str(exc).split(': ', 1)[-1]} (use e.g. '0-59')") from None
        else:
            raise ValueError(f"{source}: splits.{name} must be a range string or a list, got {spec!r}")
        for e in envs:
            if not 0 <= e < N_ENVS:
                raise ValueError(f"{source}: splits.{name} holds env {e}, outside 0..{N_ENVS - 1}")
            if e in seen:
                raise ValueError(f"{source}: env {e} is in both splits {seen[e]!r} and {name!r}")
            if (e in HELDOUT_ENVS) != (name == HELDOUT_SPLIT):
                lo, hi = HELDOUT_ENVS.start, HELDOUT_ENVS.stop - 1
                what = "a held-out environment" if e in HELDOUT_ENVS else "not a held-out environment"
                raise ValueError(f"{source}: splits.{name} holds env {e}, {what} ({lo}-{hi}); only the "
                                 f"{HELDOUT_SPLIT!r} split holds held-out environments, and only those")
            seen[e] = name
        out[name] = envs
    return out


def _parse_planner(raw, source) -> dict:
    if isinstance(raw, str):
        if not raw:
            raise ValueError(f"{source}: 'planner' must not be empty")
        return {"name": raw, "init_args": {}}
    if isinstance(raw, dict) and "name" in raw and "class_path" not in raw:   # normalised form
        spec = _parse_planner(raw["name"], source) | {"init_args": dict(raw.get("init_args") or {})}
        try:
            check_class_paths(spec, "planner")
        except ValueError as exc:
            raise ValueError(f"{source}: {exc}") from None
        return spec
    if isinstance(raw, dict):
        extra = sorted(set(raw) - {"class_path", "init_args"})
        if extra or "class_path" not in raw:
            raise ValueError(f"{source}: 'planner' must be a registry name or "
                             f"{{class_path, init_args}}; got keys {sorted(raw)}")
        if not isinstance(raw["class_path"], str) or not raw["class_path"]:
            raise ValueError(f"{source}: planner.class_path must be a string, got {raw['class_path']!r}")
        init_args = raw.get("init_args") or {}
        if not isinstance(init_args, dict):
            raise ValueError(f"{source}: planner.init_args must be a mapping, got {init_args!r}")
        spec = {"class_path": raw["class_path"], "init_args": dict(init_args)}
        try:
            check_class_paths(spec, "planner")
        except ValueError as exc:
            raise ValueError(f"{source}: {exc}") from None
        return spec
    raise ValueError(f"{source}: 'planner' must be a registry name or {{class_path, init_args}}, got {raw!r}")


def _parse_scene(raw, source, defaults: dict) -> dict:
    """The ``scene`` keys over the space's ``defaults`` (``ExpertData.scene_defaults``)."""
    if not isinstance(raw, dict):
        raise ValueError(f"{source}: 'scene' must be a mapping, got {raw!r}")
    unknown = sorted(set(raw) - set(defaults))
    if unknown:
        raise ValueError(f"{source}: unknown scene key(s) {unknown}; known: {sorted(defaults)}")
    out = dict(defaults)
    for k in ("n_spheres", "n_boxes", "seed"):
        if k in raw:
            out[k] = _int(raw[k], f"scene.{k}", 0, source)
    if "size_scale" in raw:
        v = raw["size_scale"]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
            raise ValueError(f"{source}: 'scene.size_scale' must be a positive number, got {v!r}")
        out["size_scale"] = float(v)
    return out
