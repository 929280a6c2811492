"""A checkpoint carries its planning defaults: ``hybrid_samples``, ``hybrid_temperature`` and
``hybrid_polish`` (trained into the module's hyper-parameters) and its objective's steps;
``Hybrid.from_checkpoint`` plans with them unless told otherwise, and a checkpoint without them
keeps the paper's 20 x 8, T 1, no polish."""
import lightning.pytorch as pl
import pytest
import torch
from run_fakes import straight_batches

from lit_symplan.lightning import build_module, model_config_from_files
from lit_symplan.planners.hybrid import Hybrid


def _ckpt(tmp_path, name, **extra):
    cfg = model_config_from_files(["configs/cells/reduced.yaml", "configs/scale/tiny.yaml"])
    if "steps" in extra:
        cfg["objective"]["init_args"]["steps"] = extra.pop("steps")
    module = build_module({**cfg, **extra})
    torch.manual_seed(0)
    trainer = pl.Trainer(max_epochs=1, limit_train_batches=1, logger=False, enable_checkpointing=False,
                         enable_progress_bar=False, enable_model_summary=False, num_sanity_val_steps=0,
                         default_root_dir=tmp_path)
    trainer.fit(module, train_dataloaders=straight_batches(1))
    path = tmp_path / f"{name}.ckpt"
    trainer.save_checkpoint(path)
    return path


def test_a_distilled_checkpoint_plans_with_its_own_settings(tmp_path):
    fast = Hybrid.from_checkpoint(_ckpt(tmp_path, "fast", hybrid_samples=4, steps=2))
    assert (fast.samples, fast.steps) == (4, 2)
    assert fast.describe()["samples"] == 4 and fast.describe()["steps"] == 2
    told = Hybrid.from_checkpoint(tmp_path / "fast.ckpt", samples=7, steps=3)     # explicit settings win
    assert (told.samples, told.steps) == (7, 3)
    plain = Hybrid.from_checkpoint(_ckpt(tmp_path, "plain"))                       # control: 20 x 8
    assert (plain.samples, plain.steps) == (20, 8)
    assert (plain.temperature, plain.polish) == (1.0, None)


def test_a_checkpoint_records_its_temperature_and_polish(tmp_path):
    path = _ckpt(tmp_path, "cold", hybrid_samples=2, hybrid_steps=3, hybrid_temperature=0.5, hybrid_polish=15)
    cold = Hybrid.from_checkpoint(path)
    assert (cold.samples, cold.steps, cold.temperature, cold.polish.iters) == (2, 3, 0.5, 15)
    assert cold.sampler.planning_defaults == {"samples": 2, "steps": 3, "temperature": 0.5, "polish": 15}
    d = cold.describe()
    assert (d["temperature"], d["polish_iters"]) == (0.5, 15)
    told = Hybrid.from_checkpoint(path, steps=2, temperature=1.0, polish=0)        # explicit settings win
    assert (told.steps, told.temperature, told.polish) == (2, 1.0, None)


def test_hybrid_samples_is_checked():
    cfg = model_config_from_files(["configs/cells/reduced.yaml", "configs/scale/tiny.yaml"])
    with pytest.raises(ValueError, match="hybrid_samples must be an integer >= 1 or null, got 0"):
        build_module({**cfg, "hybrid_samples": 0})
    with pytest.raises(ValueError, match="hybrid_samples"):            # the config's type check
        build_module({**cfg, "hybrid_samples": 2.5})
    assert build_module({**cfg, "hybrid_samples": 3}).hparams["hybrid_samples"] == 3     # control
    with pytest.raises(ValueError, match="hybrid_steps must be an integer >= 1 or null, got 0"):
        build_module({**cfg, "hybrid_steps": 0})
    with pytest.raises(ValueError, match="hybrid_polish must be an integer >= 0 or null, got -1"):
        build_module({**cfg, "hybrid_polish": -1})
    with pytest.raises(ValueError, match="hybrid_temperature: temperature must be a finite number > 0"):
        build_module({**cfg, "hybrid_temperature": 0.0})
    m = build_module({**cfg, "hybrid_temperature": 0.5, "hybrid_polish": 0})
    assert m.planning_defaults == {"temperature": 0.5, "polish": 0}


def test_the_shipped_fast_checkpoint_plans_with_one_sample_of_one_step_and_a_polish():
    from lit_symplan import shipped_checkpoint
    from lit_symplan.objectives import Reflow
    hybrid = Hybrid.from_checkpoint(shipped_checkpoint("fast_cpu"))
    assert (hybrid.samples, hybrid.steps, hybrid.temperature, hybrid.polish.iters) == (1, 1, 0.5, 5)
    assert hybrid.sampler.objective.steps == 2          # its own sampling default stays the student's 2
    assert isinstance(hybrid.sampler.objective, Reflow) and hybrid.sampler.name == "reduced_local_reflow"
