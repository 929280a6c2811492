"""Resumption after a kill, corrupt/foreign shards, and --verify (with negative controls)."""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from gen_helpers import TESTS_DATA, interrupted_after, shard_files, toy_config

from lit_symplan.cli.main import main as cli
from lit_symplan.data.generate import generate
from lit_symplan.data.shards import load_shard, save_shard, shard_scene
from lit_symplan.data.verify import verify_dataset


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted run of the toy config (SlowDetour, which sleeps only if TOY_SLEEP is set)."""
    out = tmp_path_factory.mktemp("ref")
    generate(toy_config("SlowDetour"), out=out, progress=False)
    return out


@pytest.mark.parametrize("n", [1, 5])
def test_resume_after_interrupt_is_identical(tmp_path, reference, n):
    cfg = toy_config("SlowDetour")
    with interrupted_after(n), pytest.raises(KeyboardInterrupt):
        generate(cfg, out=tmp_path, progress=False)
    man = json.loads((tmp_path / "manifest.json").read_text())
    assert not man["complete"] and len(man["envs"]) < 6
    assert list((tmp_path / ".partial").rglob("chunk_*.npz"))          # finished chunks were kept
    if man["envs"]:                                                    # what exists verifies
        rep = verify_dataset(tmp_path)
        assert rep.ok and len(rep.missing) == 6 - len(man["envs"]), rep.table()
    s = generate(cfg, out=tmp_path, progress=False)
    assert s.manifest["complete"] and not (tmp_path / ".partial").exists()
    # the resumed run redid only what was missing, and the result is byte-identical
    tasks = [(e, c) for e in cfg.envs for c in range(cfg.n_chunks)]
    # the n chunks whose completion the generator recorded; the one that finished as the kill
    # came was never recorded (its sha256 unknown), so it is redone, not trusted
    done_before = sum(len(cfg.chunk_range(c)) for _, c in tasks[:n]) * cfg.runs_per_pair
    assert s.runs_this_call == 6 * 8 * 2 - done_before
    assert shard_files(tmp_path) == shard_files(reference)
    again = generate(cfg, out=tmp_path, progress=False)
    assert again.runs_this_call == 0 and len(again.envs_skipped) == 6


def test_stale_temp_files_and_lost_manifest_entries(tmp_path, reference):
    """A kill mid-write leaves a temp file; a kill after a shard's rename leaves the manifest behind."""
    shutil.copytree(reference, tmp_path, dirs_exist_ok=True)
    (tmp_path / ".env_0002.npz.abc.tmp").write_bytes(b"PK\x03\x04 half a zip")
    os.unlink(tmp_path / "env_0003.npz")
    man = json.loads((tmp_path / "manifest.json").read_text())
    del man["envs"]["1"]
    (tmp_path / "manifest.json").write_text(json.dumps(man))
    s = generate(toy_config("SlowDetour"), out=tmp_path, progress=False)
    assert s.envs_generated == [3] and s.manifest["complete"]
    ref = json.loads((reference / "manifest.json").read_text())
    assert s.manifest["envs"]["1"]["sha256"] == ref["envs"]["1"]["sha256"]
    assert shard_files(tmp_path) == shard_files(reference)


@pytest.mark.slow
def test_resume_after_sigkill_of_a_real_process(tmp_path, reference):
    """SIGKILL the CLI while it works, rerun it, compare with the uninterrupted reference."""
    cfg_file = tmp_path / "toy.yaml"
    cfg_file.write_text(yaml.safe_dump({**toy_config("SlowDetour").data_dict(), "chunk_pairs": 3,
                                        "workers": 1}))
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(TESTS_DATA), "TOY_SLEEP": "0.02", "NUMBA_NUM_THREADS": "1"}
    cmd = [sys.executable, "-m", "lit_symplan", "generate", "--config", str(cfg_file), "--out", str(out),
           "--no-progress"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 60
    while time.time() < deadline and len(list(out.glob("env_*.npz"))) < 2:
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert 2 <= len(list(out.glob("env_*.npz"))) < 6, "the kill should land mid-run"
    env["TOY_SLEEP"] = "0"
    assert subprocess.run(cmd, env=env, capture_output=True).returncode == 0
    assert shard_files(out) == shard_files(reference)


@pytest.mark.parametrize("damage", ["truncate", "garbage", "missing_goal", "missing_stats"])
def test_corrupt_shard_is_named_before_any_work(tmp_path, reference, damage):
    shutil.copytree(reference, tmp_path, dirs_exist_ok=True)
    bad = tmp_path / "env_0002.npz"
    if damage == "truncate":
        bad.write_bytes(bad.read_bytes()[: bad.stat().st_size // 2])
    elif damage == "garbage":
        bad.write_bytes(b"\x00" * 1000)
    else:
        d = load_shard(bad)
        d.pop(damage.split("_")[1])
        np.savez(bad, **d)
    os.unlink(tmp_path / "env_0003.npz")                       # there is work left to do
    if damage != "missing_stats":                              # a generator key, not a shard key
        with pytest.raises(ValueError, match="env_0002.npz"):
            load_shard(bad)
    with pytest.raises(ValueError, match="env_0002.npz"):
        generate(toy_config("SlowDetour"), out=tmp_path, progress=False)
    assert not (tmp_path / "env_0003.npz").exists()            # failed before any planning
    rep = verify_dataset(tmp_path)
    assert not rep.ok and any("env_0002.npz" in p for p in rep.problems)


def test_foreign_config_is_refused(tmp_path, reference):
    shutil.copytree(reference, tmp_path, dirs_exist_ok=True)
    with pytest.raises(ValueError, match="another config"):
        generate(toy_config("SlowDetour", pairs_per_env=9), out=tmp_path, progress=False)
    os.unlink(tmp_path / "manifest.json")                      # the shards themselves carry the hash
    with pytest.raises(ValueError, match=r"env_0000.npz was generated with another config"):
        generate(toy_config("SlowDetour", pairs_per_env=9), out=tmp_path, progress=False)


def test_verify_passes_and_catches_a_colliding_path(tmp_path, reference, capsys):
    assert cli(["generate", "--verify", str(reference), "--no-progress"]) == 0
    assert "OK" in capsys.readouterr().out
    shutil.copytree(reference, tmp_path, dirs_exist_ok=True)
    path = tmp_path / "env_0001.npz"
    d = load_shard(path)
    scene = shard_scene(d)
    # drive one interior waypoint into the centre of the first sphere (negative control)
    d["paths"][0, 0, 32] = scene.sphere_centers[0]
    keys = {k: v for k, v in d.items() if k not in ("start", "goal", "paths", "env_index")}
    save_shard(path, scene, d["start"], d["goal"], d["paths"], int(d["env_index"]), **keys)
    rep = verify_dataset(tmp_path)
    assert rep.paths_colliding >= 1 and rep.paths_checked == verify_dataset(reference).paths_checked
    assert any("env_0001.npz" in p and "collide" in p for p in rep.problems)
    assert any("sha256" in p for p in rep.problems)            # modified after it was written
    assert cli(["generate", "--verify", str(tmp_path), "--no-progress"]) == 1


def test_resume_with_other_chunking_never_mixes_chunks(tmp_path, reference):
    """Chunk files are numbered by chunk; a rerun with another chunk_pairs must redo, not reuse them."""
    with interrupted_after(4), pytest.raises(KeyboardInterrupt):
        generate(toy_config("SlowDetour", chunk_pairs=3), out=tmp_path, progress=False)
    generate(toy_config("SlowDetour", chunk_pairs=5), out=tmp_path, progress=False)
    assert shard_files(tmp_path) == shard_files(reference)

