"""Planner precision: bf16 autocast as the fast path where the hardware runs it, fp32 on request,
the geometry and float64 planners never autocast, and bf16 plans as well as fp32."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

import lit_symplan.planner as planner_module
from lit_symplan import Planner
from lit_symplan import precision as prec
from lit_symplan.benchmark import make_scene
from lit_symplan.eval.bootstrap import paired_bootstrap
from lit_symplan.eval.protocol import evaluate_sampler, problem_set
from lit_symplan.frames import base as frames_base

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "configs"
SHIPPED = ROOT / "checkpoints" / "reduced_cpu.ckpt"
BEST = ROOT / "checkpoints" / "best_cpu.ckpt"
START = np.array([0.2, -0.1, -0.3], np.float32)                   # free in make_scene(3)
GOAL = np.array([-0.8, 0.6, 0.1], np.float32)


@pytest.fixture(scope="module")
def planner():
    torch.manual_seed(0)
    return Planner.from_config(CONFIGS / "cells" / "reduced.yaml", CONFIGS / "scale" / "tiny.yaml")


def draw(planner, scene, **kw):
    return planner.sample(scene, START, GOAL, num_samples=4, steps=3,
                          generator=torch.Generator().manual_seed(1), **kw)


def test_bad_precision_is_one_line_value_error(planner):
    for bad in ("fp16", "16", None, "64", 16):
        with pytest.raises(ValueError, match="precision must be one of auto, 32, bf16"):
            prec.check_precision(bad)
    with pytest.raises(ValueError, match="precision must be one of"):
        Planner(planner.field, planner.objective, precision="half")
    with pytest.raises(ValueError, match="precision must be one of"):
        draw(planner, make_scene(3), precision="fp32")
    with pytest.raises(ValueError, match="precision must be one of"):
        planner.precision = "64"
    assert planner.precision == "auto"


def test_auto_is_bf16_exactly_where_the_cpu_has_native_bf16(planner, monkeypatch):
    for flags, native in ((frozenset({"avx512f", "amx_bf16"}), True), (frozenset({"avx512_bf16"}), True),
                          (frozenset({"avx512f", "avx2"}), False), (frozenset(), False)):
        monkeypatch.setattr(prec, "cpu_flags", lambda f=flags: f)
        prec.native_bf16.cache_clear()
        want = native and torch.backends.mkldnn.is_available()
        assert prec.native_bf16("cpu") is want
        assert planner.sample_precision == ("bf16" if want else "32")
        assert prec.resolve_precision("32", torch.device("cpu"), torch.float32) == "32"
        assert prec.resolve_precision("bf16", torch.device("cpu"), torch.float32) == "bf16"
    prec.native_bf16.cache_clear()
    assert prec.native_bf16("mps") is False


def test_bf16_autocasts_the_network_only(planner, monkeypatch):
    scene = make_scene(3)
    seen = []
    orig = frames_base.Frame.evaluate

    def spy(self, network, x_t, t, scene, start, goal):
        seen.append((torch.is_autocast_enabled("cpu"), x_t.dtype))
        return orig(self, network, x_t, t, scene, start, goal)

    monkeypatch.setattr(frames_base.Frame, "evaluate", spy)
    fused = []

    def counted(real):
        def run(*a, **k):
            fused.append(1)
            return real(*a, **k)
        return run

    # the fused sampler, by the general route or the one-query route
    monkeypatch.setattr(planner_module, "fused_sample", counted(planner_module.fused_sample))
    monkeypatch.setattr(planner_module, "sample_arrays", counted(planner_module.sample_arrays))
    x32 = draw(planner, scene, precision="32")
    assert fused and seen == []              # fp32: the whole sampling call as kernels (models.fused_tcn)
    fused.clear()
    xbf = draw(planner, scene, precision="bf16")
    assert not fused and seen == [(True, torch.float32)] * 3   # bf16: torch under autocast, waypoints float32
    assert xbf.dtype == x32.dtype == torch.float32
    assert torch.equal(xbf[:, 0], x32[:, 0]) and torch.equal(xbf[:, -1], x32[:, -1])   # pins exact
    assert not torch.equal(xbf, x32)                            # bf16 really ran ...
    assert (xbf - x32).abs().max() < 0.05                        # ... and only rounds the network
    # "32" is the plain fp32 pipeline: the kernels' samples equal the torch objective's to 1e-5
    gen = torch.Generator().manual_seed(1)
    sc = scene.to_torch(torch.float32).repeat(4)
    s = torch.as_tensor(START, dtype=torch.float32).expand(4, 3)
    g = torch.as_tensor(GOAL, dtype=torch.float32).expand(4, 3)
    ref = planner.objective.sample(planner.field, sc, s, g, steps=3, generator=gen)
    ref[:, 0], ref[:, -1] = s, g
    torch.testing.assert_close(x32, ref, atol=1e-5, rtol=0)
    assert torch.equal(x32[:, 0], ref[:, 0]) and torch.equal(x32[:, -1], ref[:, -1])


def test_a_float64_planner_is_never_autocast(planner):
    p64 = Planner(planner.field, planner.objective).double()
    try:
        assert p64.sample_precision == "64"
        scene = make_scene(3)
        assert torch.equal(draw(p64, scene), draw(p64, scene, precision="32"))
        with pytest.raises(ValueError, match="needs a float32 planner"):
            draw(p64, scene, precision="bf16")
    finally:
        p64.float()


def test_bf16_and_fp32_give_the_same_free_rate_on_the_shipped_checkpoint():
    """The shipped best planner on 10 held-out environments x 3 pairs x 8 samples: the paired
    bootstrap interval of free(bf16) - free(fp32) over environments holds 0. Negative control:
    the same interval between 8 Euler steps and 1 excludes 0, so the comparison can fail."""
    planner = Planner.from_checkpoint(BEST if BEST.exists() else SHIPPED)
    problems, scenes = problem_set(range(250, 260), 3)
    runs = {}
    for p, steps in (("bf16", 8), ("32", 8), ("32", 1)):
        planner.precision = p
        runs[p, steps] = evaluate_sampler(planner, problems, scenes, samples=8, steps=steps, seed=0,
                                          chunk=10, progress=False, name=p, warmup=False)
    assert not np.array_equal(runs["bf16", 8]["samples"], runs["32", 8]["samples"])
    b = paired_bootstrap(runs["bf16", 8], runs["32", 8], metric="free", seed=0)
    assert 5 < b["rate_b"] < 100                            # the checkpoint plans: a rate worth comparing
    assert b["ci95"][0] <= 0 <= b["ci95"][1], b
    control = paired_bootstrap(runs["32", 8], runs["32", 1], metric="free", seed=0)
    assert not control["ci95"][0] <= 0 <= control["ci95"][1], control
