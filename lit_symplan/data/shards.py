"""Expert shards: one ``env_XXXX.npz`` per environment, plain numpy, written atomically.

A shard holds the scene keys (``geometry.scene.SCENE_KEYS``) plus ``start (P,D)``, ``goal (P,D)``,
``paths (P,M,64,D)`` and ``env_index ()``, D = 3 (positions; a pose shard's reference points) or
7 (an arm shard's joint angles, ``data.expert_data``). Writes go to a temp file in the same directory,
are fsync'd, then renamed, so a shard is either complete or absent: an interrupted run
loses nothing and a rerun resumes by skipping shards that load cleanly.

The zip container is written deterministically (fixed member timestamps, stored members, key
order as given), so equal arrays give byte-identical files and a sha256 in the manifest is a
meaningful integrity check. ``np.load`` reads it like any ``np.savez`` file.
"""
from __future__ import annotations

import hashlib
import json
import os
import tempfile
import zipfile
from pathlib import Path
from typing import Mapping

import numpy as np

from ..geometry.scene import SCENE_KEYS, Scene

SHARD_KEYS = SCENE_KEYS + ("start", "goal", "paths", "env_index")


def shard_name(env_index: int) -> str:
    return f"env_{int(env_index):04d}.npz"


def atomic_write_bytes(path: Path, write_fn) -> None:
    """Call write_fn(file_object) on a temp file beside path, fsync, then rename onto path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write_fn(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)      # mkstemp makes 0600; a dataset is meant to be shared
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_json(path: Path, obj, **dumps_kwargs) -> None:
    text = json.dumps(obj, **{"indent": 2, "sort_keys": True, **dumps_kwargs})
    atomic_write_bytes(Path(path), lambda f: f.write(text.encode()))


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(Path(path), lambda f: f.write(text.encode()))


def sha256_file(path) -> str:
    """The sha256 hex digest of a file's bytes (read in 1 MiB blocks)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


_ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)


def savez_deterministic(f, arrays: Mapping[str, np.ndarray]) -> None:
    """np.savez's format (one ``<key>.npy`` member per array) without wall-clock timestamps."""
    with zipfile.ZipFile(f, "w", compression=zipfile.ZIP_STORED, allowZip64=True) as zf:
        for key, value in arrays.items():
            info = zipfile.ZipInfo(f"{key}.npy", date_time=_ZIP_EPOCH)
            info.compress_type = zipfile.ZIP_STORED
            info.external_attr = 0o644 << 16
            with zf.open(info, "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)


def save_shard(path, scene: Scene, start, goal, paths, env_index: int, **extra) -> None:
    """Atomically write one environment's shard (see module docstring for the keys)."""
    s = scene.to_numpy()
    start, goal = np.asarray(start, np.float64), np.asarray(goal, np.float64)
    paths = np.asarray(paths, np.float64)
    if paths.ndim != 4 or start.ndim != 2 or paths.shape[0] != start.shape[0] or \
            paths.shape[-1] != start.shape[-1]:
        raise ValueError(f"paths must be (P, M, 64, D) matching start (P, D); got {paths.shape} and "
                         f"{start.shape}")
    arrays = {k: getattr(s, k) for k in SCENE_KEYS}
    arrays.update(start=start, goal=goal, paths=paths, env_index=np.int64(env_index))
    arrays.update({k: np.asarray(v) for k, v in extra.items()})
    atomic_write_bytes(Path(path), lambda f: savez_deterministic(f, arrays))


def load_shard(path, mmap: bool = False) -> dict:
    """Load and validate a shard; raise ValueError naming the file if it is corrupt or incomplete."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"shard {path} does not exist")
    try:
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in SHARD_KEYS if k not in z.files]
            if missing:
                raise ValueError(f"shard {path} is missing keys {missing}")
            d = {k: z[k] for k in z.files}
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        raise ValueError(f"shard {path} is corrupt or truncated ({type(exc).__name__}: {exc})") from None
    except ValueError as exc:
        if str(path) in str(exc):
            raise
        raise ValueError(f"shard {path} is corrupt ({exc})") from None
    P = d["start"].shape[0]
    if d["paths"].ndim != 4 or d["paths"].shape[0] != P or d["goal"].shape != d["start"].shape:
        raise ValueError(f"shard {path} has inconsistent shapes: start {d['start'].shape}, "
                         f"goal {d['goal'].shape}, paths {d['paths'].shape}")
    for k in ("start", "goal", "paths"):
        if not np.all(np.isfinite(d[k])):
            raise ValueError(f"shard {path} holds NaN/inf in {k!r}")
    return d


def shard_scene(d: dict) -> Scene:
    return Scene.from_dict(d)
