"""ExpertDataModule: environment split, batch layout, deterministic shuffling, bad inputs."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from lit_symplan.benchmark import make_scene, training_pairs
from lit_symplan.data import ExpertDataModule
from lit_symplan.data.datamodule import EpochShuffleSampler
from lit_symplan.data.shards import save_shard, shard_name
from lit_symplan.geometry import sdf


def write_tiny_shards(root, envs, pairs, per_pair, seed=0):
    """Straight-line-plus-bump paths; odd paths of each pair stored time-reversed."""
    rng = np.random.default_rng(seed)
    tau = np.linspace(0, 1, 64)[:, None]
    for e in envs:
        s, g = training_pairs(e, pairs)
        paths = np.empty((pairs, per_pair, 64, 3))
        for p in range(pairs):
            for j in range(per_pair):
                x = s[p] + tau * (g[p] - s[p]) + rng.uniform(0,
                                                             0.2) * np.sin(np.pi * tau) * rng.normal(size=3)
                x[0], x[-1] = s[p], g[p]
                paths[p, j] = x[::-1] if j % 2 else x
        save_shard(root / shard_name(e), make_scene(e), s, g, paths, env_index=e)
    return root


@pytest.fixture(scope="module")
def shards(tmp_path_factory):
    return write_tiny_shards(tmp_path_factory.mktemp("dm_shards"), envs=(0, 1, 2, 248, 249, 250), pairs=4,
                             per_pair=4)


def test_split_never_touches_heldout_and_is_disjoint(shards):
    dm = ExpertDataModule(str(shards), train_envs=2, val_envs=2, batch_size=4)
    assert dm.train_env_ids == [0, 1] and dm.val_env_ids == [248, 249]
    assert 250 not in dm.env_ids
    dm = ExpertDataModule(str(shards), train_envs=3, val_envs=[0], batch_size=4)
    assert dm.train_env_ids == [1, 2, 248] and dm.val_env_ids == [0]


@pytest.mark.parametrize("kw,match", [
    ({"val_envs": [250]}, "held-out"),
    ({"val_envs": [7]}, "no shard"),
    ({"train_envs": 9}, "train_envs=9"),
    ({"batch_size": 0}, "batch_size"),
])
def test_bad_arguments_name_the_value(shards, kw, match):
    args = {"root": str(shards), "train_envs": 2, "val_envs": 1, "batch_size": 4} | kw
    with pytest.raises(ValueError, match=match):
        ExpertDataModule(**args)


def test_missing_or_empty_root(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        ExpertDataModule(str(tmp_path / "nope"), train_envs=1)
    with pytest.raises(FileNotFoundError, match="no env_XXXX.npz"):
        ExpertDataModule(str(tmp_path), train_envs=1)


def test_batch_layout_and_scene_gather(shards):
    dm = ExpertDataModule(str(shards), train_envs=3, val_envs=1, batch_size=8, paths_per_pair=3)
    dm.setup("fit")
    assert len(dm.train_set) == 3 * 4 * 3 and len(dm.val_set) == 1 * 4 * 1
    batch = next(iter(dm.train_dataloader()))
    B = 8
    assert batch["paths"].shape == (B, 64, 3) and batch["paths"].dtype == torch.float32
    assert batch["start"].shape == batch["goal"].shape == (B, 3)
    assert torch.equal(batch["paths"][:, 0], batch["start"]) and torch.equal(batch["paths"][:, -1],
                                                                             batch["goal"])
    assert batch["env_index"].dtype == torch.long and set(batch["env_index"].tolist()) <= {0, 1, 2}
    sc = batch["scene"]
    assert sc.batch_shape == (B,) and sc.sphere_centers.dtype == torch.float32
    assert sc.sphere_count.shape == (B,)
    # each row's scene is that row's environment: it matches the shard exactly (float32)
    for i in range(B):
        e = int(batch["env_index"][i])
        ref = np.load(shards / shard_name(e))
        np.testing.assert_allclose(sc[i].sphere_centers.numpy(), ref["sphere_centers"], atol=1e-6)
        np.testing.assert_allclose(sc[i].box_rotations.numpy(), ref["box_rotations"], atol=1e-6)
    # negative control: a different environment's scene differs
    assert not np.allclose(np.load(shards / shard_name(0))["sphere_centers"],
                           np.load(shards / shard_name(1))["sphere_centers"])
    d = sdf(batch["paths"][:, :1].double(), sc.to_torch(torch.float64))   # batched scene x points works
    assert d.shape == (B, 1)


def test_reversed_paths_get_their_own_endpoints(shards):
    dm = ExpertDataModule(str(shards), train_envs=1, val_envs=0, batch_size=16)
    dm.setup("fit")
    ref = np.load(shards / shard_name(0))
    env, p1 = dm.train_set[1]          # pair 0, path 1: stored reversed
    np.testing.assert_allclose(p1[0], ref["goal"][0], atol=1e-6)
    np.testing.assert_allclose(p1[-1], ref["start"][0], atol=1e-6)


def test_shuffle_depends_only_on_seed_and_epoch():
    a, b = EpochShuffleSampler(50, seed=3), EpochShuffleSampler(50, seed=3)
    a.set_epoch(2)
    b.set_epoch(2)
    assert list(a) == list(b)
    b.set_epoch(3)
    assert list(a) != list(b)                          # negative control: epochs differ
    assert list(EpochShuffleSampler(50, seed=4)) != list(EpochShuffleSampler(50, seed=3))
    assert sorted(a) == list(range(50))


def test_workers_give_the_same_batches(shards):
    kw = dict(root=str(shards), train_envs=2, val_envs=1, batch_size=5, seed=1)
    d0, d2 = ExpertDataModule(**kw, num_workers=0), ExpertDataModule(**kw, num_workers=2)
    d0.setup()
    d2.setup()
    b0, b2 = list(d0.train_dataloader()), list(d2.train_dataloader())
    assert len(b0) == len(b2)
    for x, y in zip(b0, b2):
        assert torch.equal(x["paths"], y["paths"]) and torch.equal(x["env_index"], y["env_index"])


def test_corrupt_shard_is_named(tmp_path):
    root = write_tiny_shards(_mk(tmp_path / "d"), envs=(0, 1), pairs=2, per_pair=2)
    (root / shard_name(1)).write_bytes(b"not a zip")
    dm = ExpertDataModule(str(root), train_envs=1, val_envs=[1], batch_size=2)
    with pytest.raises(ValueError, match="env_0001.npz"):
        dm.setup("fit")


def test_path_not_between_its_endpoints_is_refused(tmp_path):
    root = write_tiny_shards(_mk(tmp_path / "d"), envs=(0,), pairs=2, per_pair=2)
    d = dict(np.load(root / shard_name(0)))
    from lit_symplan.geometry.scene import Scene
    paths = d["paths"].copy()
    paths[1, 0, -1] += 0.1
    save_shard(root / shard_name(0), Scene.from_dict(d), d["start"], d["goal"], paths, env_index=0)
    dm = ExpertDataModule(str(root), train_envs=1, val_envs=0, batch_size=2)
    with pytest.raises(ValueError, match=r"path \[1,0\]"):
        dm.setup()


def test_cache_rebuilt_when_shard_changes(tmp_path):
    root = write_tiny_shards(_mk(tmp_path / "d"), envs=(0,), pairs=2, per_pair=2)
    ExpertDataModule(str(root), train_envs=1, val_envs=0, batch_size=2).setup()
    write_tiny_shards(root, envs=(0,), pairs=3, per_pair=2, seed=5)
    dm = ExpertDataModule(str(root), train_envs=1, val_envs=0, batch_size=2)
    dm.setup()
    assert len(dm.train_set) == 6


def _mk(p):
    p.mkdir(parents=True, exist_ok=True)
    return p


def test_padding_runs_are_never_used_and_pairs_keep_their_reversals(tmp_path):
    """Generator layout: rows 2k / 2k+1 are pair k forward / reversed; n_valid marks padding."""
    root = _mk(tmp_path / "d")
    s, g = training_pairs(0, 2)
    S, G = np.repeat(s, 2, 0), np.repeat(g, 2, 0)
    S[1::2], G[1::2] = g, s                                   # reversed rows stored as (g, s)
    tau = np.linspace(0, 1, 64)[None, :, None]
    line = S[:, None] + tau * (G - S)[:, None]                # (4, 64, 3)
    paths = np.repeat(line[:, None], 3, 1)                    # (4 rows, 3 runs, 64, 3)
    n_valid = np.array([3, 3, 1, 1])
    save_shard(root / shard_name(0), make_scene(0), S, G, paths, env_index=0, n_valid=n_valid,
               pair_index=np.array([0, 0, 1, 1]), reversed=np.array([0, 1, 0, 1]))
    dm = ExpertDataModule(str(root), train_envs=1, val_envs=0, batch_size=2)
    dm.setup()
    assert len(dm.train_set) == 3 + 3 + 1 + 1
    assert [dm.train_set.locate(i)[1:] for i in range(8)] == [(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2),
                                                               (2, 0), (3, 0)]
    dm = ExpertDataModule(str(root), train_envs=1, val_envs=0, batch_size=2, pairs_per_env=1,
                          paths_per_pair=2)
    dm.setup()
    assert [dm.train_set.locate(i)[1] for i in range(len(dm.train_set))] == [0, 0, 1, 1]


def test_test_split_reads_only_heldout_shards(shards):
    dm = ExpertDataModule(str(shards), train_envs=2, val_envs=1, batch_size=4)
    assert dm.test_env_ids == [250] and 250 not in dm.env_ids
    batch = next(iter(dm.test_dataloader()))
    assert set(batch["env_index"].tolist()) == {250}
    ref = np.load(shards / shard_name(250))
    np.testing.assert_allclose(batch["scene"][0].sphere_centers.numpy(), ref["sphere_centers"], atol=1e-6)
    with pytest.raises(ValueError, match="test_envs"):
        ExpertDataModule(str(shards), train_envs=2, val_envs=1, test_envs=[251])


def test_a_validation_count_never_takes_training_envs(shards):
    # shards: 0, 1, 2, 248, 249 (+ held-out 250); a count draws only from 240..249
    with pytest.raises(ValueError, match="240..249"):
        ExpertDataModule(str(shards), train_envs=1, val_envs=3)
    assert ExpertDataModule(str(shards), train_envs=1, val_envs=[2, 248]).val_env_ids == [2, 248]
