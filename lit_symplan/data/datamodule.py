"""Expert shards as a LightningDataModule: (environment, pair, path) triples, scenes gathered per batch.

Every shard type: point-mass shards give paths (B, 64, 3), pose shards (``expert_data``,
``state_space`` "se3") pose paths (B, 64, 7) from ``paths_pose``, arm shards (``state_space``
"panda") joint paths (B, 64, 7); ``space_name`` says which, and one module never mixes them.

Environments 250..299 are held out and are only read by ``test``. Training uses
the first ``train_envs`` shards with env < 250 that are not validation environments;
validation uses ``val_envs`` (an explicit list, or the N highest-index shards in 240..249).

Memory: the paper's 250 x 600 pairs x 30 paths x 64 x 3 waypoints are ~3.5 GB in float32,
~6.9 GB in the shards' float64. ``prepare_data`` therefore converts each selected shard once
into a float32 ``.npy`` cache beside it (``<root>/.f32cache/``, validated through
``load_shard``, atomic) and ``setup`` opens those caches memory-mapped, so worker processes
share pages and only touched paths are read. With ``<root>/manifest.json`` (what ``generate``
writes) every shard read must be one of its finished environments with the sha256 recorded
there; a shard changed after generate wrote it is refused. A directory without a manifest is
read unchecked, with a warning.

The cache is trusted no more than the shard: its ``env_XXXX.json`` records the sha256 of the
shard it was built from (which must be the manifest's) and of each cache file, and every use
(``prepare_data``, ``setup``) rehashes the cache files against it, so an edited
``.paths.npy`` or ``.scene.npz`` is rebuilt from the (checked) shard, never trained on.

Each environment's scene is held once, stacked and padded into a torch float32 batch
``Scene`` (E, ...); a training batch (the dict the objectives consume, see ``collate``)
gathers its rows by environment index, which is a handful of tensor indexings.

Shuffling is a function of ``(seed, epoch)`` only (``EpochShuffleSampler``), so a run resumed
from a checkpoint at an epoch boundary sees the same order as an uninterrupted one; under DDP
Lightning wraps the sampler in a distributed sampler.
"""
from __future__ import annotations

import json
import re
import warnings
from pathlib import Path
from typing import Iterator, Optional, Sequence, Union

import lightning.pytorch as pl
import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset, Sampler

from ..constants import HELDOUT_START
from ..geometry.scene import SCENE_KEYS, Scene
from .expert_data import shard_space
from .manifest import read_manifest, sha256_file
from .shards import atomic_write_bytes, atomic_write_json, load_shard, shard_name

VAL_POOL = range(HELDOUT_START - 10, HELDOUT_START)   # where a validation *count* draws from (every preset's)
_SHARD_RE = re.compile(r"^env_(\d{4,})\.npz$")
CACHE_VERSION = 3
ENDPOINT_ATOL = 1e-5


def list_shards(root: Union[str, Path]) -> dict[int, Path]:
    """{env_index: path} for every ``env_XXXX.npz`` under root (temp files are ignored)."""
    root = Path(root)
    out = {}
    for p in root.iterdir():
        m = _SHARD_RE.match(p.name)
        if m and p.is_file():
            out[int(m.group(1))] = p
    return dict(sorted(out.items()))


# ---------------------------------------------------------------------------------- cache
CACHE_FILES = ("paths", "scene")          # the cache's data files; "meta" describes them


def _cache_paths(cache_dir: Path, env: int) -> dict[str, Path]:
    stem = f"env_{env:04d}"
    return {"paths": cache_dir / f"{stem}.paths.npy", "meta": cache_dir / f"{stem}.json",
            "scene": cache_dir / f"{stem}.scene.npz"}


def _shard_stamp(shard: Path) -> dict:
    """What any change to the file changes: rewriting it, or resetting its mtime, moves ctime."""
    st = Path(shard).stat()
    return {"version": CACHE_VERSION, "size": st.st_size, "mtime_ns": st.st_mtime_ns,
            "ctime_ns": st.st_ctime_ns, "inode": st.st_ino}


def manifest_sha256(root: Path) -> dict[int, str] | None:
    """{env: sha256} of the shards ``generate`` finished under root, or None without a manifest."""
    man = read_manifest(root)
    if man is None:
        return None
    envs = man["envs"].items()
    return {int(e): str(v["sha256"]) for e, v in envs if isinstance(v, dict) and v.get("sha256")}


def _oriented_endpoints(d: dict, shard: Path) -> tuple[np.ndarray, np.ndarray]:
    """Per-path (start, goal), (P, M, 3) each, taken from the path's own endpoints.

    A shard may store time reversals inside a pair (path runs goal -> start) or as separate
    (g, s) pairs; either way a training sample's start/goal must be its path's first/last
    waypoint, and each must be the pair's start or goal. Anything else is a corrupt shard.
    """
    paths, s, g = d["paths"], d["start"][:, None, :], d["goal"][:, None, :]
    first, last = paths[:, :, 0], paths[:, :, -1]
    fwd = (np.abs(first - s).max(-1) <= ENDPOINT_ATOL) & (np.abs(last - g).max(-1) <= ENDPOINT_ATOL)
    rev = (np.abs(first - g).max(-1) <= ENDPOINT_ATOL) & (np.abs(last - s).max(-1) <= ENDPOINT_ATOL)
    bad = ~(fwd | rev)
    if bad.any():
        p, m = map(int, np.argwhere(bad)[0])
        raise ValueError(f"shard {shard}: path [{p},{m}] does not run between its pair's start and goal "
                         f"(first {first[p, m].tolist()}, last {last[p, m].tolist()})")
    return first, last


def build_cache(shard: Path, cache_dir: Path, sha256: str | None = None) -> None:
    """Validate one shard (its sha256 against ``sha256`` when given, load_shard, endpoint check)
    and write its float32 cache atomically, keyed by the shard's sha256 and stamp."""
    shard = Path(shard)
    stamp = _shard_stamp(shard)             # before reading: a change while we read moves it
    digest = sha256_file(shard)
    if sha256 is not None and digest != sha256:
        raise ValueError(f"shard {shard}: sha256 {digest[:12]}... is not the manifest's {sha256[:12]}...: "
                         f"the file changed after generate wrote it (regenerate it)")
    d = load_shard(shard)
    _oriented_endpoints(d, shard)
    env = int(d["env_index"])
    if f"env_{env:04d}.npz" != shard.name:
        raise ValueError(f"shard {shard} holds env_index {env}, which does not match its file name")
    cp = _cache_paths(cache_dir, env)
    data = shard_space(d)
    paths32 = np.ascontiguousarray(data.states(d, shard)[2], dtype=np.float32)         # (R, M, 64, D)
    space = data.name
    atomic_write_bytes(cp["paths"], lambda f: np.save(f, paths32))
    R, M = d["paths"].shape[:2]
    n_valid = np.asarray(d.get("n_valid", np.full(R, M)), np.int64)
    pair_index = np.asarray(d.get("pair_index", np.arange(R)), np.int64)
    if n_valid.shape != (R,) or n_valid.min(initial=1) < 1 or n_valid.max(initial=0) > M:
        raise ValueError(f"shard {shard}: n_valid must be (R,) = ({R},) with 1 <= n_valid <= {M}, "
                         f"got {n_valid.tolist()[:8]}")
    if pair_index.shape != (R,):
        raise ValueError(f"shard {shard}: pair_index must be (R,) = ({R},), got {pair_index.shape}")
    scene = {k: np.asarray(d[k], np.float64) for k in SCENE_KEYS}
    atomic_write_bytes(cp["scene"], lambda f: np.savez(f, **scene, row_valid=n_valid, row_pair=pair_index,
                                                        space=np.array(space)))
    atomic_write_json(cp["meta"], {**stamp, "sha256": digest, "shape": list(paths32.shape),
                                   "files": {k: sha256_file(cp[k]) for k in CACHE_FILES}})


def cache_is_fresh(shard: Path, cache_dir: Path, env: int, sha256: str | None = None) -> bool:
    """The cache was built from this very file (stamp) and, when given, from these bytes
    (sha256), and its own files are the bytes it wrote (their sha256, recomputed now)."""
    cp = _cache_paths(cache_dir, env)
    if not all(p.exists() for p in cp.values()):
        return False
    try:
        meta = json.loads(cp["meta"].read_text())
    except (OSError, json.JSONDecodeError):
        return False
    stamp = _shard_stamp(shard)
    same_file = all(meta.get(k) == v for k, v in stamp.items())
    if not (same_file and (sha256 is None or meta.get("sha256") == sha256)):
        return False
    files = meta.get("files") or {}
    return all(files.get(k) == sha256_file(cp[k]) for k in CACHE_FILES)


# ---------------------------------------------------------------------------------- dataset
class ExpertPaths(Dataset):
    """(env, row, path) triples over memory-mapped float32 path arrays.

    files[k]: the ``.npy`` cache of local environment k, shape (R_k, M_k, 64, D) (a row is a
    start-goal pair, a time-reversed pair being its own row). rows[k]: the row indices used;
    counts[k]: how many paths of each used row (its valid runs, capped by paths_per_pair).
    Item i -> (local env index, path (64,3) float32). The memmaps are opened lazily in each
    process and never pickled, so worker processes (fork or spawn) share the page cache
    instead of copying the arrays.
    """

    def __init__(self, files: Sequence[Path], rows: Sequence[np.ndarray], counts: Sequence[np.ndarray],
                 local_env: Sequence[int]):
        self.files = [str(f) for f in files]
        self.rows = [np.asarray(r, np.int64) for r in rows]
        self.row_offsets = [np.concatenate([[0], np.cumsum(np.asarray(c, np.int64))]) for c in counts]
        self.local_env = list(local_env)
        self.offsets = np.concatenate([[0],
                                       np.cumsum([int(o[-1]) for o in self.row_offsets])]).astype(np.int64)
        self._arrays = None

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_arrays"] = None
        return state

    @property
    def arrays(self) -> list[np.ndarray]:
        if self._arrays is None:
            self._arrays = [np.load(f, mmap_mode="r", allow_pickle=False) for f in self.files]
        return self._arrays

    def __len__(self) -> int:
        return int(self.offsets[-1])

    def locate(self, i: int) -> tuple[int, int, int]:
        """Item i -> (local dataset env k, row, path)."""
        if not 0 <= i < len(self):
            raise IndexError(i)
        k = int(np.searchsorted(self.offsets, i, side="right") - 1)
        r = int(i - self.offsets[k])
        j = int(np.searchsorted(self.row_offsets[k], r, side="right") - 1)
        return k, int(self.rows[k][j]), int(r - self.row_offsets[k][j])

    def __getitem__(self, i: int):
        k, row, path = self.locate(i)
        return self.local_env[k], np.array(self.arrays[k][row, path])


class EpochShuffleSampler(Sampler[int]):
    """A permutation of range(n) that depends only on (seed, epoch); Lightning calls set_epoch."""

    def __init__(self, n: int, seed: int, shuffle: bool = True):
        self.n, self.seed, self.shuffle, self.epoch = int(n), int(seed), shuffle, 0

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)

    def __iter__(self) -> Iterator[int]:
        if not self.shuffle:
            return iter(range(self.n))
        g = torch.Generator().manual_seed(self.seed * 1_000_003 + self.epoch)
        return iter(torch.randperm(self.n, generator=g).tolist())

    def __len__(self) -> int:
        return self.n


class SceneCollate:
    """Collate (local env, path) items into the training batch dict.

    Returns {"paths": (B,64,D) float32, "start": (B,D), "goal": (B,D) (the paths' own first and
    last waypoints), "scene": torch float32 ``Scene`` batched over B (padded, with counts),
    "env_index": (B,) long}. Scenes are gathered from one stacked (E, ...) tensor per field.
    """

    def __init__(self, scenes: Scene, env_index: torch.Tensor):
        self.scenes, self.env_index = scenes, env_index

    def __call__(self, items):
        local = torch.as_tensor([e for e, _ in items], dtype=torch.long)
        paths = torch.from_numpy(np.stack([p for _, p in items]))
        sc = self.scenes
        scene = Scene(**{k: getattr(sc, k)[local] for k in SCENE_KEYS},
                      sphere_count=sc.sphere_count[local], box_count=sc.box_count[local])
        return {"paths": paths, "start": paths[:, 0].clone(), "goal": paths[:, -1].clone(),
                "scene": scene, "env_index": self.env_index[local]}


# ---------------------------------------------------------------------------------- module
class ExpertDataModule(pl.LightningDataModule):
    """Expert trajectories for training and validation, one shard per environment.

    Args:
        root: directory of ``env_XXXX.npz`` shards (``generate --out``).
        train_envs: K, the number of training environments: the first K shards with env < 250
            that are not validation environments (the paper: 60).
        val_envs: validation environments, a list (each < 250) or N for the N highest-index
            shards in 240..249 (where every data preset puts its validation split; a count
            never eats into training envs). Disjoint from training; 0 or [] disables it.
        batch_size: samples per training batch; ``val_batch_size`` defaults to it.
        num_workers: DataLoader worker processes (0 = load in the main process).
        seed: shuffling seed; the order of epoch e is a function of (seed, e) only.
        paths_per_pair: use at most this many paths of each row (None = all valid runs; a
            shard's ``n_valid`` marks padding, which is never used).
        pairs_per_env: use at most this many start-goal pairs of each environment, with their
            time-reversed rows (None = all).
        val_paths_per_pair: paths per pair in validation (default 1: a cheaper, still
            environment-disjoint validation loss).
        cache_dir: where float32 memmap caches go (default ``<root>/.f32cache``).
        pin_memory: DataLoader pin_memory (GPU runs).
        test_envs: environments for ``test`` (the loss on expert paths of held-out envs,
            each >= 250); None = every held-out shard under root. Read only by ``test``;
            the paper's protocol itself is ``python -m lit_symplan evaluate``.
    """

    def __init__(self, root: str, train_envs: int = 60, val_envs: Union[list[int], int] = 10,
                 batch_size: int = 256, val_batch_size: Optional[int] = None, num_workers: int = 0,
                 seed: int = 0, paths_per_pair: Optional[int] = None,
                 pairs_per_env: Optional[int] = None, val_paths_per_pair: Optional[int] = 1,
                 cache_dir: Optional[str] = None, pin_memory: bool = False,
                 test_envs: Optional[list[int]] = None):
        super().__init__()
        self.save_hyperparameters(logger=False)   # the loggers get the sectioned config (run_record.py)
        self.root = Path(root)
        if not self.root.is_dir():
            raise FileNotFoundError(f"data root {str(root)!r} does not exist or is not a directory "
                                    f"(generate shards with `python -m lit_symplan generate --out DIR`)")
        for name, v in (("train_envs", train_envs), ("batch_size", batch_size)):
            if int(v) < 1:
                raise ValueError(f"{name} must be >= 1, got {v}")
        for name, v in (("paths_per_pair", paths_per_pair), ("pairs_per_env", pairs_per_env),
                        ("val_paths_per_pair", val_paths_per_pair), ("val_batch_size", val_batch_size)):
            if v is not None and int(v) < 1:
                raise ValueError(f"{name} must be >= 1 or null, got {v}")
        if num_workers < 0:
            raise ValueError(f"num_workers must be >= 0, got {num_workers}")
        all_shards = list_shards(self.root)
        self.heldout_shards = {e: p for e, p in all_shards.items() if e >= HELDOUT_START}
        shards = {e: p for e, p in all_shards.items() if e < HELDOUT_START}
        if not shards:
            raise FileNotFoundError(f"data root {str(root)!r} holds no env_XXXX.npz shards with env < "
                                    f"{HELDOUT_START}")
        self.shards = shards
        self.val_env_ids = self._choose_val(val_envs, sorted(shards))
        candidates = [e for e in sorted(shards) if e not in set(self.val_env_ids)]
        if train_envs > len(candidates):         # never topped up from validation or held-out shards
            shown = candidates if len(candidates) <= 12 else candidates[:6] + ["..."] + candidates[-3:]
            raise ValueError(f"train_envs={train_envs} exceeds the {len(candidates)} training candidates "
                             f"under {str(root)!r} (shards with env < {HELDOUT_START}, validation envs "
                             f"{self.val_env_ids} excluded): {shown}")
        self.train_env_ids = candidates[:train_envs]
        self.cache_dir = Path(cache_dir) if cache_dir else self.root / ".f32cache"
        self.sha256 = manifest_sha256(self.root)
        if self.sha256 is None:
            warnings.warn(f"{str(root)!r} has no manifest.json: its shards are not checked against the "
                          f"sha256 generate recorded", stacklevel=2)
        self.batch_size, self.num_workers, self.seed = int(batch_size), int(num_workers), int(seed)
        self.val_batch_size = int(val_batch_size or batch_size)
        if test_envs is not None:
            bad = [e for e in test_envs if int(e) not in self.heldout_shards]
            if bad:
                raise ValueError(f"test_envs {bad} have no held-out shard (env >= {HELDOUT_START}) under "
                                 f"{str(root)!r}")
        self.test_env_ids = sorted(self.heldout_shards if test_envs is None else {int(e) for e in test_envs})
        self.test_set = None
        self.space_name: Optional[str] = None    # "r3", "se3" or "panda", read off the shards by setup
        self._checked: dict[int, tuple] = {}      # env -> file stamps when this process last hashed it
        self._ready = False

    @staticmethod
    def _choose_val(val_envs, available: list[int]) -> list[int]:
        if isinstance(val_envs, bool):
            raise ValueError(f"val_envs must be a list of env indices or a count, got {val_envs!r}")
        if isinstance(val_envs, int):
            pool = [e for e in available if e in VAL_POOL]
            if val_envs < 0 or val_envs > len(pool):
                raise ValueError(f"val_envs={val_envs}: a count takes the highest shards in "
                                 f"{VAL_POOL.start}..{VAL_POOL.stop - 1}, and there are {len(pool)} "
                                 f"(give an explicit list to validate elsewhere)")
            return pool[len(pool) - val_envs:] if val_envs else []
        val = sorted({int(e) for e in val_envs})
        held = [e for e in val if e >= HELDOUT_START or e < 0]
        if held:
            raise ValueError(f"val_envs {held} are not allowed: validation envs must lie in "
                             f"0..{HELDOUT_START - 1} "
                             f"({HELDOUT_START}.. are the held-out test set)")
        missing = [e for e in val if e not in available]
        if missing:
            raise ValueError(f"val_envs {missing} have no shard under the data root")
        return val

    # -------------------------------------------------------------------- lifecycle
    @property
    def env_ids(self) -> list[int]:
        """All environments this module reads: training first, then validation."""
        return self.train_env_ids + self.val_env_ids

    def prepare_data(self) -> None:
        """Validate each selected shard once and (re)build its float32 memmap cache."""
        self.cache_dir.mkdir(parents=True, exist_ok=True)
        for e in self.env_ids:
            self._ensure_cache(self.shards[e], e)

    def _expected_sha256(self, env: int) -> str | None:
        if self.sha256 is None:
            return None
        if env not in self.sha256:
            raise ValueError(f"shard {shard_name(env)} under {str(self.root)!r} is not a finished "
                             "environment "
                             f"of its manifest.json (no sha256 to check it against)")
        return self.sha256[env]

    def _ensure_cache(self, shard: Path, env: int) -> None:
        want = self._expected_sha256(env)
        if self._checked.get(env) == self._stamps(shard, env):
            return              # hashed by this process already, and no file has changed since
        if not cache_is_fresh(shard, self.cache_dir, env, want):
            build_cache(shard, self.cache_dir, want)
        self._checked[env] = self._stamps(shard, env)

    def _stamps(self, shard: Path, env: int) -> tuple:
        cp = _cache_paths(self.cache_dir, env)
        files = [shard] + [cp[k] for k in ("meta",) + CACHE_FILES]
        return tuple(tuple(_shard_stamp(f).values()) if f.exists() else None for f in files)

    def _load_group(self, shards: dict[int, Path], envs: list[int]) -> Scene:
        """Validate/cache these envs, read their row info; return their stacked float32 scenes."""
        self.cache_dir.mkdir(parents=True, exist_ok=True)
        scenes, spaces = [], set()
        for e in envs:
            self._ensure_cache(shards[e], e)
            with np.load(_cache_paths(self.cache_dir, e)["scene"], allow_pickle=False) as z:
                scenes.append(Scene.from_dict({k: z[k] for k in SCENE_KEYS}))
                self._rows[e] = (z["row_valid"], z["row_pair"])
                spaces.add(str(z["space"]) if "space" in z.files else "r3")   # caches before poses: r3
        spaces |= {self.space_name} - {None}          # the test split must match the training one
        if len(spaces) > 1:
            raise ValueError(f"data root {str(self.root)!r} mixes shards of state spaces {sorted(spaces)}")
        self.space_name = spaces.pop()
        return Scene.stack(scenes).to_torch(dtype=torch.float32)              # (E, ...) padded

    def setup(self, stage: Optional[str] = None) -> None:
        if stage == "test" and self.test_set is None:
            if not self.test_env_ids:
                raise FileNotFoundError(f"`test` needs held-out shards (env >= {HELDOUT_START}) under "
                                        f"{str(self.root)!r}; there are none")
            self._rows = getattr(self, "_rows", {})
            self.test_scenes = self._load_group(self.heldout_shards, self.test_env_ids)
            self.test_set = self._dataset(self.test_env_ids, self.hparams.val_paths_per_pair,
                                          self.hparams.pairs_per_env, offset=0)
        if self._ready:
            return
        self._rows = getattr(self, "_rows", {})
        self.scenes = self._load_group(self.shards, self.env_ids)
        self.scene_env_index = torch.as_tensor(self.env_ids, dtype=torch.long)  # local -> env
        hp = self.hparams
        self.train_set = self._dataset(self.train_env_ids, hp.paths_per_pair, hp.pairs_per_env, offset=0)
        self.val_set = (self._dataset(self.val_env_ids, hp.val_paths_per_pair, hp.pairs_per_env,
                                      offset=len(self.train_env_ids)) if self.val_env_ids else None)
        self._ready = True

    def _dataset(self, envs, per_pair_cap, pairs_cap, offset: int) -> ExpertPaths:
        rows, counts = [], []
        for e in envs:
            valid, pair = self._rows[e]
            keep = np.arange(len(valid))
            if pairs_cap is not None:   # the first pairs_cap distinct pairs, with their reversals
                first = list(dict.fromkeys(pair.tolist()))[:pairs_cap]
                keep = keep[np.isin(pair, first)]
            c = valid[keep] if per_pair_cap is None else np.minimum(valid[keep], per_pair_cap)
            rows.append(keep)
            counts.append(c)
        files = [_cache_paths(self.cache_dir, e)["paths"] for e in envs]
        return ExpertPaths(files, rows, counts, range(offset, offset + len(envs)))

    def collate(self) -> SceneCollate:
        return SceneCollate(self.scenes, self.scene_env_index)

    def _loader(self, ds, batch_size, shuffle: bool, collate=None) -> DataLoader:
        # Own generator: creating an iterator never draws from the global RNG, which carries the
        # training noise (so a resumed run draws the same noise as an uninterrupted one).
        return DataLoader(ds, batch_size=batch_size, sampler=EpochShuffleSampler(len(ds), self.seed, shuffle),
                          num_workers=self.num_workers, collate_fn=collate or self.collate(),
                          generator=torch.Generator().manual_seed(self.seed),
                          persistent_workers=self.num_workers > 0, pin_memory=self.hparams.pin_memory,
                          drop_last=shuffle and len(ds) > batch_size)

    def train_dataloader(self) -> DataLoader:
        return self._loader(self.train_set, self.batch_size, shuffle=True)

    def val_dataloader(self):
        if self.val_set is None:
            return []
        return self._loader(self.val_set, self.val_batch_size, shuffle=False)

    def test_dataloader(self) -> DataLoader:
        if self.test_set is None:
            self.setup("test")
        collate = SceneCollate(self.test_scenes, torch.as_tensor(self.test_env_ids, dtype=torch.long))
        return self._loader(self.test_set, self.val_batch_size, shuffle=False, collate=collate)

    def scene_for(self, env_index: int) -> Scene:
        """The unbatched torch float32 scene of one environment this module holds."""
        return self.scenes[self.env_ids.index(int(env_index))]

    def state_dict(self) -> dict:
        """What a resumed run must match, and what ``evaluate`` records of the data a model saw:
        the number of training paths, the sha256 of the manifest that vouches for them and, read
        from that manifest, the data config's ``directions`` (None: every direction) and
        ``config_hash`` (neither key without a manifest: what the data are is then unknown)."""
        man = self.root / "manifest.json"
        train = getattr(self, "train_set", None)
        state = {"train_env_ids": list(self.train_env_ids), "val_env_ids": list(self.val_env_ids),
                 "seed": self.seed, "train_paths": None if train is None else int(len(train)),
                 "manifest_sha256": sha256_file(man) if man.is_file() else None}
        recorded = read_manifest(self.root)
        if recorded is not None:
            # a manifest written before `directions` existed lacks the key: its data had every direction
            state |= {"directions": (recorded.get("config") or {}).get("directions"),
                      "config_hash": recorded["config_hash"]}
        return state

    def load_state_dict(self, state: dict) -> None:
        # A resumed run must train on the same environments; anything else is a different run.
        for k in ("train_env_ids", "val_env_ids"):
            if k in state and list(state[k]) != list(getattr(self, k)):
                raise ValueError(f"checkpoint was trained with {k}={state[k]}, but this data module "
                                 f"selects {getattr(self, k)}")
