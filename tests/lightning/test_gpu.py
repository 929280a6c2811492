"""On a CUDA device (``-m gpu``; skipped without one): Planner sampling in bf16 autocast and
fit in bf16-mixed, both on cuda. benchmarks/device_check.py runs these first."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from lit_symplan import Planner
from lit_symplan.benchmark import make_scene

pytestmark = [pytest.mark.gpu,
              pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")]

SHIPPED = Path(__file__).resolve().parents[2] / "checkpoints" / "reduced_cpu.ckpt"
START, GOAL = np.array([0.2, -0.1, -0.3], np.float32), np.array([-0.8, 0.6, 0.1],
                                                                np.float32)   # free in env 3


def test_planner_samples_on_cuda_in_bf16():
    planner = Planner.from_checkpoint(SHIPPED, map_location="cuda")
    assert planner.device.type == "cuda"
    assert planner.sample_precision == ("bf16" if torch.cuda.is_bf16_supported() else "32")
    gen = torch.Generator().manual_seed(0)
    x = planner.sample(make_scene(3), START, GOAL, num_samples=8, steps=8, generator=gen)
    assert x.device.type == "cuda" and x.shape == (8, 64, 3) and torch.isfinite(x).all()
    assert torch.equal(x[:, 0].cpu(), torch.as_tensor(START).expand(8, 3))
    # the same noise on the CPU in fp32: bf16 on the GPU only rounds the network
    cpu = Planner.from_checkpoint(SHIPPED, precision="32")
    y = cpu.sample(make_scene(3), START, GOAL, num_samples=8, steps=8,
                   generator=torch.Generator().manual_seed(0))
    assert (x.cpu() - y).abs().max() < 0.05


def test_fit_on_cuda_bf16_mixed(tiny_shards, tmp_path, make_fit_args):
    from lit_symplan.cli.train import make_cli
    cli = make_cli(make_fit_args(tiny_shards, tmp_path, "reduced", "--trainer.max_steps", "4",
                                 "--trainer.accelerator", "gpu", "--trainer.devices", "1",
                                 "--trainer.precision", "bf16-mixed"))
    assert cli.trainer.global_step == 4 and cli.trainer.precision == "bf16-mixed"
    assert next(cli.model.parameters()).device.type == "cuda"
    planner = Planner.from_checkpoint(tmp_path / "ckpt" / "last.ckpt", map_location="cuda")
    x = planner.sample(make_scene(3), START, GOAL, num_samples=2, steps=2)
    assert torch.isfinite(x).all()
