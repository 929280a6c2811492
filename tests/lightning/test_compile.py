"""``compile``: the trunk through torch.compile gives the eager network's loss, gradients and
samples, and a checkpoint of a compiled fit loads into an eager Planner (tiny model)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from lit_symplan.benchmark import heldout_problems, make_scene
from lit_symplan.lightning import PlannerModule, build_module, model_config_from_files
from lit_symplan.models.tcn import DilatedTCN, compile_networks
from lit_symplan.planner import Planner

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
# one worker runs these in turn: the fit below compiles nothing the tests above have not (cache hits)
pytestmark = pytest.mark.xdist_group("torch_compile")


def tiny_module(**extra) -> PlannerModule:
    torch.manual_seed(0)
    cfg = model_config_from_files([CONFIGS / "cells" / "reduced.yaml", CONFIGS / "scale" / "tiny.yaml"])
    return build_module({**cfg, **extra})


def loss_and_grads(module, batch, bf16=False):
    module.zero_grad(set_to_none=True)
    torch.manual_seed(1)
    with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
        loss = module.objective.loss(module.field, batch)
    loss.backward()
    return loss.detach(), [p.grad.clone() for p in module.field.parameters()]


def test_compile_argument_is_checked_and_default_off():
    module = tiny_module()
    assert module.hparams.compile is False
    with pytest.raises(ValueError, match="compile must be true or false"):
        PlannerModule(module.field, module.objective, compile="yes")
    with pytest.raises(ValueError, match="compile mode"):
        DilatedTCN(channels=16, n_blocks=1).set_compile("fastest")
    with pytest.raises(ValueError, match="no DilatedTCN"):
        compile_networks(torch.nn.Linear(2, 2))


def test_compiled_loss_and_gradients_match_eager(tiny_batch):
    module = tiny_module()
    eager_loss, eager_grads = loss_and_grads(module, tiny_batch)
    compile_networks(module.field)
    loss, grads = loss_and_grads(module, tiny_batch)
    torch.testing.assert_close(loss, eager_loss, rtol=1e-5, atol=1e-6)
    for g, e in zip(grads, eager_grads):
        torch.testing.assert_close(g, e, rtol=1e-4, atol=1e-5)
    assert list(module.state_dict()) == list(tiny_module().state_dict())   # names untouched


@pytest.mark.slow
def test_compiled_bf16_loss_matches_eager(tiny_batch):
    module = tiny_module()
    eager_loss, eager_grads = loss_and_grads(module, tiny_batch, bf16=True)
    compile_networks(module.field)
    loss, grads = loss_and_grads(module, tiny_batch, bf16=True)
    torch.testing.assert_close(loss, eager_loss, rtol=2e-2, atol=1e-3)      # bf16 rounding, fused or not
    cos = [torch.nn.functional.cosine_similarity(g.flatten(), e.flatten(), dim=0)
           for g, e in zip(grads, eager_grads)]
    assert min(cos) > 0.98


def _samples(planner, precision):
    p = heldout_problems()[0]
    return planner.sample(make_scene(p.env_index), np.asarray(p.start), np.asarray(p.goal), num_samples=4,
                          steps=3, generator=torch.Generator().manual_seed(0), precision=precision)


def test_compiled_planner_samples_match_eager():
    planner = Planner.from_module(tiny_module())
    eager32, eager16 = _samples(planner, "32"), _samples(planner, "bf16")
    planner.compile_mode = True
    assert planner.compile_mode == "default" and "compile='default'" in repr(planner)
    torch.testing.assert_close(_samples(planner, "32"), eager32, rtol=1e-4, atol=1e-5)
    torch.testing.assert_close(_samples(planner, "bf16"), eager16, rtol=0, atol=5e-2)
    planner.compile_mode = False
    assert planner.compile_mode is None
    torch.testing.assert_close(_samples(planner, "32"), eager32, rtol=0, atol=0)


@pytest.mark.slow
def test_compiled_fit_checkpoint_loads_eager(tiny_shards, make_fit_args, tmp_path):
    """Batches of tiny_batch's shape and no validation: the fit's training step and the samples
    below are the graphs the tests above compile (one compilation each, cached), not new ones."""
    from lit_symplan.cli.train import make_cli
    cli = make_cli(make_fit_args(tiny_shards, tmp_path, "reduced", "--trainer.max_epochs", "1",
                                 "--data.batch_size", "8", "--data.val_envs", "0", "--model.compile", "true"))
    assert cli.model.hparams.compile is True and cli.model.field.network.compile_mode == "default"
    ckpt = tmp_path / "ckpt" / "last.ckpt"
    sd = torch.load(ckpt, weights_only=True)["state_dict"]
    assert not any("_orig_mod" in k for k in sd)
    planner = Planner.from_checkpoint(ckpt)
    assert planner.compile_mode is None                     # loads eager unless asked
    compiled = Planner.from_checkpoint(ckpt, compile=True)
    torch.testing.assert_close(_samples(compiled, "32"), _samples(planner, "32"), rtol=1e-4, atol=1e-5)
