"""What a checkpoint records of its training data, and how a run's data variant is read from it.

The data config's ``directions`` and ``config_hash`` go from the data's manifest into the data
module's state (the checkpoint) and from there into the training provenance, so a model trained on
few-directions data is told apart wherever the data were generated. Negative control: the same
checkpoint with the record stripped (as an older checkpoint is) is recognised only by the legacy
rule, the name of its data directory, which here says nothing.
"""
from __future__ import annotations

import json
from pathlib import Path

import pytest
from gen_helpers import toy_config

from lit_symplan.cli.main import main as cli
from lit_symplan.data import ExpertDataModule
from lit_symplan.data.generate import generate
from lit_symplan.eval.provenance import checkpoint_training, data_variant, variant_words
from lit_symplan.eval.runs import data_variant_of, load_run

RECORD = ("data_directions", "data_config_hash")
CONFIGS = Path(__file__).resolve().parents[2] / "configs"


@pytest.fixture(scope="module")
def few_ckpt(tmp_path_factory):
    """A tiny reduced model fit on toy few-directions data in a directory named 'mine'."""
    root = tmp_path_factory.mktemp("record")
    cfg = toy_config(directions=1)
    generate(cfg, out=root / "mine", progress=False)
    assert cli(["fit", "--config", str(CONFIGS / "cells" / "reduced.yaml"), "--config",
                str(CONFIGS / "scale" / "tiny.yaml"),
                "--data.root", str(root / "mine"), "--trainer.max_epochs", "1",
                "--trainer.default_root_dir", str(root / "fit"), "--checkpoint.dirpath", str(root / "ckpt"),
                "--trainer.enable_progress_bar", "false", "--trainer.enable_model_summary", "false",
                "--trainer.logger", "false"]) == 0
    return sorted((root / "ckpt").rglob("last.ckpt"))[0], cfg, root


def test_a_few_directions_checkpoint_is_the_variant_in_any_directory(few_ckpt):
    ckpt, cfg, root = few_ckpt
    tr = checkpoint_training(ckpt)
    assert tr["data_directions"] == 1 and tr["data_config_hash"] == cfg.config_hash()
    assert tr["data_root"].endswith("mine")
    assert data_variant({"training": tr}) == "directions=1"
    assert variant_words("directions=1").startswith("one start-goal direction per environment")
    stripped = {k: v for k, v in tr.items() if k not in RECORD}
    assert data_variant({"training": stripped}) is None                 # the directory name says nothing


def test_an_evaluation_of_it_carries_the_record(few_ckpt):
    """evaluate's provenance (verified against the checkpoint when the run is read back) says so."""
    ckpt, _, root = few_ckpt
    out = root / "eval"
    assert cli(["evaluate", "--ckpt", str(ckpt), "--envs", "250", "--pairs", "2", "--samples", "2",
                "--out", str(out), "--no-progress", "--no-floors"]) == 0
    tr = json.loads((out / "metrics.json").read_text())["provenance"]["training"]
    assert tr["data_directions"] == 1
    assert data_variant_of(load_run(out)) == "directions=1"


def test_ordinary_data_record_every_direction(tmp_path):
    """The ordinary data's state says directions None (ordinary), which the record keeps even in a
    directory with the legacy name; without a manifest nothing is recorded."""
    cfg = toy_config()
    generate(cfg, out=tmp_path / "cpu_one_direction", progress=False)
    state = ExpertDataModule(str(tmp_path / "cpu_one_direction"), train_envs=4, val_envs=2).state_dict()
    assert state["directions"] is None and state["config_hash"] == cfg.config_hash()
    legacy_dir = str(tmp_path / "cpu_one_direction")
    assert data_variant({"training": {"data_root": legacy_dir, "data_directions": None}}) is None
    assert data_variant({"training": {"data_root": legacy_dir}}) == "directions=1"      # the legacy rule
    (tmp_path / "cpu_one_direction" / "manifest.json").unlink()
    with pytest.warns(UserWarning, match="no manifest.json"):
        bare = ExpertDataModule(str(tmp_path / "cpu_one_direction"), train_envs=4, val_envs=2)
    assert not {"directions", "config_hash"} & set(bare.state_dict())
