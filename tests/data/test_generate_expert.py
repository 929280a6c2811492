"""The shipped tiny preset with the real expert (RRT-Connect + shortcut + resample + CHOMP)."""
from __future__ import annotations

from pathlib import Path

import pytest
from gen_helpers import shard_files

from lit_symplan.cli.main import main as cli
from lit_symplan.data.config import load_config
from lit_symplan.data.generate import generate

TINY = Path(__file__).resolve().parents[2] / "configs" / "data" / "tiny.yaml"


@pytest.mark.slow
def test_tiny_preset_with_the_expert_is_deterministic_and_verifies(tmp_path, capsys):
    assert cli(["generate", "--config", str(TINY), "--out", str(tmp_path / "a"), "--no-progress"]) == 0
    assert "dataset complete" in capsys.readouterr().out
    assert cli(["generate", "--verify", str(tmp_path / "a"), "--no-progress"]) == 0
    # other chunking, same bytes: the expert is a function of (scene, pair, generator) alone
    cfg = load_config(TINY).override(chunk_pairs=8)
    s = generate(cfg, out=tmp_path / "b", progress=False)
    assert shard_files(tmp_path / "a") == shard_files(tmp_path / "b")
    c = s.manifest["counts"]
    assert c["envs_done"] == 6 and c["runs"] == 96 and c["runs_ok"] >= 0.8 * c["runs"]


def test_expert_shards_do_not_depend_on_load(tmp_path, monkeypatch):
    """The same config and seed, once with every RRT-Connect edge check >= 5 ms slower (a loaded
    machine): byte-identical shards, since the planner's budget is an iteration count."""
    import time

    from lit_symplan.planners import ompl_rrt
    cfg = load_config(TINY).override(workers=1)
    cfg = type(cfg).from_dict({**cfg.as_dict(), "splits": {"train": [1]}, "pairs_per_env": 3})
    generate(cfg, out=tmp_path / "idle", progress=False)
    real = ompl_rrt.segment_free

    def slow(*a):
        time.sleep(0.005)
        return real(*a)
    monkeypatch.setattr(ompl_rrt, "segment_free", slow)
    generate(cfg, out=tmp_path / "loaded", progress=False)
    idle, loaded = shard_files(tmp_path / "idle"), shard_files(tmp_path / "loaded")
    assert list(idle) == ["env_0001.npz"] and idle == loaded
