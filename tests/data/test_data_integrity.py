"""Data that cannot be silently wrong: fit reads only the bytes generate recorded (manifest
sha256), the cache follows the file, and a resumed generate re-verifies what it skips."""
from __future__ import annotations

import os
import shutil

import numpy as np
import pytest
from gen_helpers import toy_config

from lit_symplan.data import ExpertDataModule
from lit_symplan.data.datamodule import _cache_paths
from lit_symplan.data.generate import generate
from lit_symplan.data.shards import load_shard, save_shard, shard_scene


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("ds")
    generate(toy_config("SlowDetour"), out=out, progress=False)
    return out


def _copy(dataset, tmp_path):
    shutil.copytree(dataset, tmp_path / "d")
    return tmp_path / "d"


def _rewrite_as_straight_lines(path):
    """A valid shard, endpoints intact, whose paths are now straight lines (through obstacles)."""
    d = load_shard(path)
    tau = np.linspace(0, 1, d["paths"].shape[2])[None, None, :, None]
    s, g = d["paths"][:, :, :1], d["paths"][:, :, -1:]
    lines = s + tau * (g - s)
    keys = {k: v for k, v in d.items() if k not in ("start", "goal", "paths", "env_index")}
    save_shard(path, shard_scene(d), d["start"], d["goal"], lines, int(d["env_index"]), **keys)


def _dm(root):
    return ExpertDataModule(str(root), train_envs=2, val_envs=[248], batch_size=4)


def test_fit_refuses_a_rewritten_shard(dataset, tmp_path):
    root = _copy(dataset, tmp_path)
    _dm(root).setup()                                   # control: the generated data loads
    _rewrite_as_straight_lines(root / "env_0001.npz")
    with pytest.raises(ValueError, match=r"shard .*env_0001.npz: sha256 .* is not the manifest's"):
        _dm(root).setup()


def test_a_touched_back_shard_is_still_rehashed(dataset, tmp_path):
    """Resetting size and mtime to the old values does not keep a stale cache: ctime moves."""
    root = _copy(dataset, tmp_path)
    _dm(root).setup()
    shard = root / "env_0000.npz"
    st = shard.stat()
    data = bytearray(shard.read_bytes())
    data[-30] ^= 0xFF                                    # same size, other bytes
    shard.write_bytes(bytes(data))
    os.utime(shard, ns=(st.st_atime_ns, st.st_mtime_ns))
    with pytest.raises(ValueError, match="env_0000.npz: sha256"):
        _dm(root).setup()


def test_the_cache_is_keyed_by_the_sha256(dataset, tmp_path):
    import json
    root = _copy(dataset, tmp_path)
    _dm(root).setup()
    meta = json.loads(_cache_paths(root / ".f32cache", 0)["meta"].read_text())
    man = json.loads((root / "manifest.json").read_text())
    assert meta["sha256"] == man["envs"]["0"]["sha256"]
    man["envs"]["0"]["sha256"] = "0" * 64                 # the manifest now names other bytes
    (root / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(ValueError, match="env_0000.npz: sha256"):
        _dm(root).setup()


def test_a_shard_the_manifest_does_not_list_is_refused(dataset, tmp_path):
    import json
    root = _copy(dataset, tmp_path)
    man = json.loads((root / "manifest.json").read_text())
    del man["envs"]["1"]
    (root / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(ValueError,
                       match="env_0001.npz .* is not a finished environment of its manifest.json"):
        _dm(root).setup()


def test_without_a_manifest_the_shards_load_with_a_warning(dataset, tmp_path):
    root = _copy(dataset, tmp_path)
    (root / "manifest.json").unlink()
    _rewrite_as_straight_lines(root / "env_0001.npz")
    with pytest.warns(UserWarning, match="no manifest.json"):
        _dm(root).setup()


def test_a_resumed_generate_reverifies_what_it_skips(dataset, tmp_path):
    root = _copy(dataset, tmp_path)
    generate(toy_config("SlowDetour"), out=root, progress=False)     # control: an intact dataset resumes
    _rewrite_as_straight_lines(root / "env_0002.npz")
    with pytest.raises(ValueError, match=r"env_0002.npz is not the file this dataset's manifest recorded"):
        generate(toy_config("SlowDetour"), out=root, progress=False)
