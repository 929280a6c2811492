"""Every paper cell x the tiny scale parses, links and instantiates; cell files stay minimal."""
from __future__ import annotations

from pathlib import Path

import pytest
import torch
import yaml

from lit_symplan.lightning import build_module, model_config_from_files
from lit_symplan.lightning.config import check_class_paths

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
CELLS = sorted(p.stem for p in (CONFIGS / "cells").glob("*.yaml"))
PAPER_CELLS = {"world", "query_conditioned", "translation", "reduced", "world_se3_aug", "reduced_roll_aug",
               "reduced_fa", "reduced_so2", "world_local", "reduced_local", "reduced_so2_local",
               "world_ddpm", "reduced_ddpm"}
# every mechanism x {global only, + local geometry}
PAPER_CELLS |= {f"{c}_local" for c in ("world", "query_conditioned", "translation", "reduced",
                                       "world_se3_aug",
                                       "reduced_roll_aug", "reduced_fa", "reduced_so2")}
COND_DIM = {"World": 6, "QueryConditioned": 6, "Translation": 3, "Reduced": 1, "FrameAveraging": 1}


def test_every_paper_cell_has_a_config():
    assert PAPER_CELLS <= set(CELLS)


@pytest.mark.parametrize("cell", CELLS)
def test_cell_is_minimal_and_names_itself(cell):
    data = yaml.safe_load((CONFIGS / "cells" / f"{cell}.yaml").read_text())
    assert set(data) == {"model"}, "a cell file holds only its difference from base.yaml (model section)"
    assert data["model"]["name"] == cell
    check_class_paths(data, cell)      # no class outside lit_symplan, no code


@pytest.mark.parametrize("cell", CELLS)
def test_cell_tiny_instantiates_and_runs(cell, tiny_batch):
    cfg = model_config_from_files([CONFIGS / "cells" / f"{cell}.yaml", CONFIGS / "scale" / "tiny.yaml"])
    module = build_module(cfg, origin=cell)
    assert module.name == cell
    frame = type(module.field.frame).__name__
    assert module.field.network.cond_dim == COND_DIM[frame]      # linked, never written in a cell
    assert module.field.network.local_geometry == cell.endswith("_local")
    assert ("SO2" in type(module.field.network).__name__) == ("so2" in cell)
    assert ("DDPM" in type(module.objective).__name__) == cell.endswith("_ddpm")
    assert (module.augmentation is not None) == ("_aug" in cell)
    loss = module.objective.loss(module.field, tiny_batch)
    assert loss.shape == () and torch.isfinite(loss)


def test_scales_change_only_the_size():
    sizes = {}
    for scale in ("tiny", "cpu", "paper"):
        cfg = model_config_from_files([CONFIGS / "cells" / "reduced.yaml",
                                       CONFIGS / "scale" / f"{scale}.yaml"])
        sizes[scale] = sum(p.numel() for p in build_module(cfg).field.parameters())
    assert sizes["tiny"] < sizes["cpu"] < sizes["paper"]
    assert abs(sizes["paper"] - 2.16e6) / 2.16e6 < 0.005          # paper Sec. 4.1: 2.16M


def test_later_files_override_and_base_is_implicit(tmp_path):
    extra = tmp_path / "lr.yaml"
    extra.write_text("model:\n  lr: 0.5\n")
    cfg = model_config_from_files([CONFIGS / "cells" / "world.yaml", extra])
    assert cfg["lr"] == 0.5 and cfg["field"]["init_args"]["frame"]["class_path"].endswith("World")
    assert cfg["objective"]["class_path"].endswith("FlowMatching")     # from base.yaml


@pytest.mark.parametrize("text,match", [
    ("model:\n  field:\n    init_args:\n      frame: {class_path: lit_symplan.frames.Nope}\n", "Nope"),
    ("model:\n  lrr: 0.1\n", "lrr"),
    ("model:\n  objective: {class_path: os.system}\n", "os.system"),
])
def test_bad_model_config_names_the_problem(tmp_path, text, match):
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    with pytest.raises(ValueError, match=match):
        model_config_from_files([bad])


@pytest.mark.parametrize("cell", CELLS)
def test_cell_tiny_instantiates_through_the_fit_cli(cell, tiny_shards, tmp_path, make_fit_args):
    """The exact `fit --config cells/<cell>.yaml --config scale/tiny.yaml` path, without running."""
    from lit_symplan.cli.train import make_cli
    cli = make_cli(make_fit_args(tiny_shards, tmp_path, cell), run=False)
    assert cli.model.name == cell and cli.datamodule.train_env_ids == [0, 1, 2, 3]
    assert cli.trainer.max_epochs == 2 and cli.trainer.gradient_clip_val == 1.0
