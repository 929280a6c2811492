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
