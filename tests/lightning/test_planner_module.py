"""PlannerModule parts against closed forms: lr schedule, EMA update, plain hparams, val noise."""
from __future__ import annotations

import math
from pathlib import Path

import pytest
import torch

from lit_symplan.lightning import (
    EMAWarmupAverage,
    PlannerModule,
    WarmupCosine,
    build_module,
    is_plain,
    model_config_from_files,
)

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


@pytest.fixture(scope="module")
def tiny_config():
    return model_config_from_files([CONFIGS / "cells" / "reduced.yaml", CONFIGS / "scale" / "tiny.yaml"])


def test_warmup_cosine_closed_form():
    f = WarmupCosine(warmup=10, total=110, min_ratio=0.1)
    assert f(0) == pytest.approx(0.1) and f(9) == pytest.approx(1.0)
    assert f(10) == pytest.approx(1.0)
    assert f(60) == pytest.approx(0.1 + 0.9 * 0.5 * (1 + math.cos(math.pi * 0.5)))
    assert f(110) == pytest.approx(0.1) and f(500) == pytest.approx(0.1)
    assert WarmupCosine(5, float("inf"), 0.1)(1000) == 1.0           # unknown length: constant


def test_ema_update_matches_closed_form():
    avg = EMAWarmupAverage(decay=0.99)
    a, c = [torch.tensor([1.0, 2.0])], [torch.tensor([3.0, 6.0])]
    n = 50
    b = min(0.99, (1 + n) / (10 + n))
    avg(a, c, torch.tensor(n))
    assert torch.allclose(a[0], b * torch.tensor([1.0, 2.0]) + (1 - b) * torch.tensor([3.0, 6.0]))
    ints = [torch.tensor([1])]
    avg(ints, [torch.tensor([7])], torch.tensor(3))                      # counters are copied
    assert ints[0].item() == 7
    with pytest.raises(ValueError, match="decay"):
        EMAWarmupAverage(1.0)


def test_is_plain():
    assert is_plain({"a": [1, 2.0, "x", None, (True,)]})
    assert not is_plain({"a": torch.nn.Linear(1, 1)}) and not is_plain(object())


def test_from_config_keeps_a_plain_rebuildable_config(tiny_config):
    m = build_module(tiny_config)
    assert is_plain(dict(m.hparams)) and m.hparams["field"]["class_path"].endswith("VelocityField")
    again = build_module({k: v for k, v in m.hparams.items()})
    sd_a, sd_b = m.state_dict(), again.state_dict()
    assert sd_a.keys() == sd_b.keys() and all(sd_a[k].shape == sd_b[k].shape for k in sd_a)


def test_module_from_python_objects_stores_no_objects(tiny_config):
    m = build_module(tiny_config)
    direct = PlannerModule(m.field, m.objective, name="direct", lr=3e-4)
    assert is_plain(dict(direct.hparams)) and "field" not in direct.hparams
    assert direct.hparams["lr"] == 3e-4 and not direct._rebuildable


@pytest.mark.parametrize("kw,match", [({"lr": 0.0}, "lr"), ({"ema_decay": 1.0}, "ema_decay"),
                                      ({"min_lr_ratio": 2.0}, "min_lr_ratio"), ({"warmup_steps": -1},
                                                                                "warmup")])
def test_bad_hyperparameters(tiny_config, kw, match):
    with pytest.raises(ValueError, match=match):
        build_module({**tiny_config, **kw})


def test_validation_loss_is_deterministic_and_leaves_global_rng(tiny_config, tiny_batch):
    m = build_module(tiny_config)
    m.log = lambda *a, **k: None                       # no trainer attached
    torch.manual_seed(123)
    before = torch.get_rng_state()
    a, b = m.validation_step(tiny_batch, 0), m.validation_step(tiny_batch, 0)
    assert torch.equal(a, b)
    assert torch.equal(before, torch.get_rng_state())
    assert not torch.equal(a, m.validation_step(tiny_batch, 1))     # control: other batch, other noise


def test_weight_decay_skips_biases_and_norms(tiny_config):
    m = build_module(tiny_config)
    opt = m.configure_optimizers()["optimizer"]
    decay, no_decay = opt.param_groups
    assert decay["weight_decay"] == tiny_config["weight_decay"] and no_decay["weight_decay"] == 0.0
    assert all(p.dim() >= 2 for p in decay["params"]) and all(p.dim() < 2 for p in no_decay["params"])
    n = sum(p.numel() for g in opt.param_groups for p in g["params"])
    assert n == sum(p.numel() for p in m.field.parameters())


def _network_dtypes(module, batch, step) -> set:
    """The dtypes the trunk's 1x1 convolutions (``rows.linear_rows``) produced while ``step`` ran."""
    from lit_symplan.models import tcn
    seen = set()
    original = tcn.linear_rows
    tcn.linear_rows = lambda conv, h: (lambda out: seen.add(out.dtype) or out)(original(conv, h))
    try:
        step()
    finally:
        tcn.linear_rows = original
    return seen


@pytest.mark.parametrize("precision,native,expect", [
    ("32", True, torch.float32),
    ("bf16", False, torch.bfloat16),                   # forced, even where emulated
    ("auto", True, torch.bfloat16),
    ("auto", False, torch.float32),                    # no AMX / AVX512-BF16: fp32
])
def test_training_precision_autocasts_the_network_by_hardware(tiny_config, tiny_batch, monkeypatch,
                                                              precision, native, expect):
    import lit_symplan.precision as prec
    monkeypatch.setattr(prec, "native_bf16", lambda *a, **k: native)
    m = build_module({**tiny_config, "precision": precision})
    m.log = lambda *a, **k: None
    assert _network_dtypes(m, tiny_batch, lambda: m.training_step(tiny_batch, 0)) == {expect}
    assert _network_dtypes(m, tiny_batch, lambda: m.validation_step(tiny_batch, 0)) == {expect}
    loss = m.training_step(tiny_batch, 0)
    assert loss.dtype == torch.float32 and torch.isfinite(loss)


def test_training_precision_is_checked_and_defaults_to_fp32(tiny_config):
    assert build_module(tiny_config).network_precision() == "32"      # the paper's cells, unchanged
    with pytest.raises(ValueError, match="precision must be one of auto, 32, bf16, got 'bf16-mixed'"):
        build_module({**tiny_config, "precision": "bf16-mixed"})
