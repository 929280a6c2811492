"""Data that cannot be silently wrong: fit reads only the bytes generate recorded (manifest
sha256), the cache follows the file and its own bytes, a resumed generate re-derives what it
skips from the config and seed, and train_envs never reaches past the training candidates."""
from __future__ import annotations

import json
import os
import shutil

import numpy as np
import pytest
import torch
from gen_helpers import toy_config

from lit_symplan.data import ExpertDataModule
from lit_symplan.data.datamodule import _cache_paths
from lit_symplan.data.generate import generate
from lit_symplan.data.shards import load_shard, save_shard, shard_scene
from lit_symplan.data.verify import verify_dataset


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


# ------------------------------------------------------------------ the training cache
def _first_batch(root):
    dm = _dm(root)
    dm.setup()
    return next(iter(dm.train_dataloader()))


@pytest.mark.parametrize("edit", ["paths_plus_10", "scene_zeroed"])
def test_an_edited_cache_is_rebuilt_never_trained_on(dataset, tmp_path, edit):
    root = _copy(dataset, tmp_path)
    clean = _first_batch(root)                                   # builds the caches
    cp = _cache_paths(root / ".f32cache", 0)
    if edit == "paths_plus_10":
        np.save(cp["paths"], np.load(cp["paths"]) + 10)
    else:
        with np.load(cp["scene"]) as z:
            d = {k: z[k] for k in z.files}
        for k in ("sphere_radii", "box_half_extents"):
            d[k] = np.zeros_like(d[k])
        np.savez(cp["scene"], **d)
    edited = cp["paths" if edit == "paths_plus_10" else "scene"].read_bytes()
    again = _first_batch(root)
    # negative control: the file really was edited, and the check put the shard's bytes back
    assert cp["paths" if edit == "paths_plus_10" else "scene"].read_bytes() != edited
    assert torch.equal(again["paths"], clean["paths"])
    for k in ("sphere_radii", "box_half_extents"):
        assert torch.equal(getattr(again["scene"], k), getattr(clean["scene"], k))


def test_a_cache_is_hashed_once_per_process_but_edits_still_show(dataset, tmp_path, monkeypatch):
    """prepare_data then setup hash each cache once; an edit in between is still caught."""
    from lit_symplan.data import datamodule
    root = _copy(dataset, tmp_path)
    dm = _dm(root)
    dm.prepare_data()
    calls = []
    real = datamodule.cache_is_fresh
    monkeypatch.setattr(datamodule, "cache_is_fresh", lambda *a, **k: calls.append(a[2]) or real(*a, **k))
    cp = _cache_paths(root / ".f32cache", 0)
    np.save(cp["paths"], np.load(cp["paths"]) + 10)
    dm.setup()
    assert calls == [0]                                          # only the edited env is rehashed
    assert np.abs(np.load(cp["paths"])).max() < 2                # and it was rebuilt


# ------------------------------------------------------------------ resume without the manifest's word
@pytest.mark.parametrize("lose", ["manifest", "entry"])
def test_a_resume_regenerates_what_the_manifest_does_not_vouch_for(dataset, tmp_path, lose):
    root = _copy(dataset, tmp_path)
    man_path = root / "manifest.json"
    ref = json.loads(man_path.read_text())
    _lose(root, lose, 2)
    s = generate(toy_config("SlowDetour"), out=root, progress=False)     # control: intact shards pass
    assert s.manifest["complete"] and s.manifest["envs"]["2"]["sha256"] == ref["envs"]["2"]["sha256"]
    assert s.runs_this_call > 0 and verify_dataset(root).ok               # it regenerated, not trusted
    _rewrite_as_straight_lines(root / "env_0002.npz")
    _lose(root, lose, 2)
    with pytest.raises(ValueError, match=r"env_0002.npz is not what this config and seed generate"):
        generate(toy_config("SlowDetour"), out=root, progress=False)
    man = json.loads(man_path.read_text())
    assert "2" not in man["envs"]                                         # never recorded as good
    rep = verify_dataset(root)
    assert not rep.ok and any("env_0002.npz" in p and "not a finished environment" in p
                              for p in rep.problems), rep.table()
    with pytest.raises(ValueError, match="not a finished environment"):   # and fit refuses it
        ExpertDataModule(str(root), train_envs=4, val_envs=[248], batch_size=4).setup()
    (root / "env_0002.npz").unlink()                                     # the way out the error names
    s = generate(toy_config("SlowDetour"), out=root, progress=False)
    assert s.manifest["complete"] and s.manifest["envs"]["2"]["sha256"] == ref["envs"]["2"]["sha256"]
    assert 2 in s.envs_generated and verify_dataset(root).ok


def test_an_edited_chunk_is_redone_not_joined(dataset, tmp_path):
    from gen_helpers import interrupted_after, shard_files

    from lit_symplan.data.expert_runs import chunk_path
    from lit_symplan.data.shards import savez_deterministic
    root = tmp_path / "r"
    cfg = toy_config("SlowDetour")                      # env 0: chunks 0, 1, 2 of 3, 3, 2 pairs
    with interrupted_after(2), pytest.raises(KeyboardInterrupt):
        generate(cfg, out=root, progress=False)
    chunk = chunk_path(root, 0, 0)
    with np.load(chunk) as z:
        d = {k: z[k] for k in z.files}
    d["paths"][:, :, 1:-1] += 1e-3                     # still plausible paths, other bytes
    chunk.write_bytes(b"")
    with open(chunk, "wb") as f:
        savez_deterministic(f, d)
    s = generate(cfg, out=root, progress=False)
    assert s.runs_this_call == 6 * 8 * 2 - 3 * 2         # chunk 1 reused, chunk 0 redone
    assert shard_files(root) == shard_files(dataset)    # negative control: joined, it would differ


def _lose(root, what, env):
    man_path = root / "manifest.json"
    if what == "manifest":
        man_path.unlink()
    else:
        man = json.loads(man_path.read_text())
        del man["envs"][str(env)]
        man_path.write_text(json.dumps(man))


def test_verify_without_a_manifest_is_not_ok(dataset, tmp_path):
    root = _copy(dataset, tmp_path)
    assert verify_dataset(root).ok                                        # control
    (root / "manifest.json").unlink()
    rep = verify_dataset(root)
    assert not rep.ok and any("no manifest.json" in p for p in rep.problems)


# ------------------------------------------------------------------ train_envs
def test_train_envs_beyond_the_candidates_is_an_error(dataset, tmp_path):
    """Shards 0-3, 248, 249 and a held-out 250; validation 248: five candidates, never 250."""
    root = _copy(dataset, tmp_path)
    shutil.copy(root / "env_0000.npz", root / "env_0250.npz")          # a held-out shard is present
    dm = ExpertDataModule(str(root), train_envs=5, val_envs=[248])      # control: every candidate
    assert dm.train_env_ids == [0, 1, 2, 3, 249]
    with pytest.raises(ValueError) as err:
        ExpertDataModule(str(root), train_envs=6, val_envs=[248])
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith("train_envs=6 exceeds the 5 training candidates")
    assert msg.endswith(": [0, 1, 2, 3, 249]")
