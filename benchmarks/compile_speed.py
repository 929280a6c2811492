"""Eager vs ``torch.compile``: the bf16 training step and one query, variants interleaved.

    python benchmarks/compile_speed.py [--cells reduced reduced_local] [--scales cpu paper]
                                       [--variants eager trunk net trunk_mm] [--batch 128]
                                       [--steps 12] [--queries 12] [--threads 1] [--json out.json]

Variants of the same network (same initialisation, same batches):
  * ``eager``    the network as written;
  * ``net``      ``DilatedTCN.set_compile("default")``: the network's forward after the encoder
                 (local geometry, conditioning, blocks, head) through inductor; what
                 ``PlannerModule(compile=true)`` and ``Planner(compile=True)`` use;
  * ``net_ma``   the same with mode ``max-autotune-no-cudagraphs``;
  * ``trunk``    only the residual blocks and the head compiled (local features eager);
  * ``trunk_mm`` a compiled channels-last trunk that runs each dilated convolution as ONE
                 matmul over the kernel's shifted copies (the same Conv1d parameters, read in
                 place), GroupNorm by hand in fp32 (this script only; checked against eager);
  * ``torch_sdf``, ``torch_sdf_net``  ``eager`` / ``net`` with the local-geometry features
                 computed by the torch ``sdf_and_grad`` instead of the numba row kernel that
                 ``sdf_and_grad_values`` runs on the CPU (the path before that kernel existed;
                 the same values, ``tests/geometry/test_sdf.py``).
``--baseline V`` (default eager) is the variant the speedups are against.
Training: ``BareStepper`` (loss, backward, clip, AdamW, schedule, EMA) of train_throughput.py
in bf16 autocast; for each step index every variant runs its step on the same batch before
the next index starts, so load drift from other processes hits every variant alike. Query:
``Planner.sample`` 20 samples x 8 Euler steps in bf16, interleaved the same way. Reported:
medians, and the median over steps of the per-step ratio eager / variant (> 1: variant
faster). The first call of each variant (compilation included) is reported separately
(inductor's on-disk cache makes it shorter when the same graph was compiled before). With
``--peak`` it also measures the bf16 2048² matmul rate (best of 10) at the start and at the end,
and gives each row's FLOPs (roofline.py's count, of the eager network) as a fraction of the
start's peak.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import logging
import os
import statistics
import sys
import time
import warnings
from pathlib import Path

import torch
import torch.nn.functional as F

sys.path[:0] = [str(Path(__file__).resolve().parents[1]), str(Path(__file__).resolve().parent)]
from roofline import QUERY_SAMPLES, QUERY_STEPS, counted_flops, matmul_peak  # noqa: E402
from train_throughput import BareStepper, config_for, make_batches, query_setup  # noqa: E402

from lit_symplan.geometry.sdf import sdf_and_grad  # noqa: E402
from lit_symplan.models import local_geometry  # noqa: E402
from lit_symplan.models.tcn import trunk, trunk_inputs  # noqa: E402


def _group_norm_cl(y: torch.Tensor, norm, affine: bool = True) -> torch.Tensor:
    """GroupNorm of channels-last y (B, N, C) in fp32 (as autocast runs nn.GroupNorm)."""
    B, N, C = y.shape
    g = y.float().reshape(B, N, norm.num_groups, C // norm.num_groups)
    var, mean = torch.var_mean(g, dim=(1, 3), keepdim=True, unbiased=False)
    g = ((g - mean) * torch.rsqrt(var + norm.eps)).reshape(B, N, C)
    return g * norm.weight + norm.bias if affine else g


def trunk_matmul(net, h: torch.Tensor, modulation: torch.Tensor, tokens=None, mask=None) -> torch.Tensor:
    """``tcn.trunk`` (rows in, rows out) with each dilated conv as one (B N, k C) @ (k C, C) matmul."""
    if tokens is not None:
        raise ValueError("trunk_matmul has no attention probe")
    x = h                                                                   # (B, N, C)
    N = x.shape[1]
    for i, block in enumerate(net.blocks):
        conv = block.conv
        d, k, p = conv.dilation[0], conv.kernel_size[0], conv.padding[0]
        xp = F.pad(x, (0, 0, p, p))
        cols = torch.cat([xp[:, j * d:j * d + N] for j in range(k)], -1)     # (B, N, k C)
        w = conv.weight.permute(0, 2, 1).reshape(conv.out_channels, -1)      # (C, k C), same order
        y = _group_norm_cl(F.linear(cols, w, conv.bias), block.norm, affine=False)
        y = modulation[:, i, 0, None] * y + modulation[:, i, 1, None]      # the folded norm affine + FiLM
        x = x + F.linear(F.silu(y), block.out.weight[..., 0], block.out.bias)
    gn, _, lin = net.head
    y = F.silu(_group_norm_cl(x, gn))
    return F.linear(y, lin.weight[..., 0], lin.bias)


_TRUNKS: dict = {}


def compile_trunk_only(net, fn) -> None:
    """This instance's forward with only the trunk function ``fn`` compiled (prologue eager)."""
    if fn not in _TRUNKS:
        _TRUNKS[fn] = torch.compile(fn, dynamic=False)
    compiled = _TRUNKS[fn]
    def forward(x_f, t, scene_f, cond):
        h, modulation = trunk_inputs(net, x_f, t, scene_f, cond, net.encode(scene_f, cond))
        return compiled(net, h, modulation)
    net.forward = forward


def apply_variant(field, variant: str) -> None:
    net = field.network
    if variant in ("net", "torch_sdf_net"):
        net.set_compile("default")                      # the library's compile (PlannerModule / Planner)
    elif variant == "net_ma":
        net.set_compile("max-autotune-no-cudagraphs")
    elif variant == "trunk":
        compile_trunk_only(net, trunk)
    elif variant == "trunk_mm":
        compile_trunk_only(net, trunk_matmul)
    elif variant not in ("eager", "torch_sdf"):
        raise ValueError(variant)


def check_matmul_trunk(cfg) -> float:
    """max |trunk_matmul - trunk| in fp32 on random features (the two must agree)."""
    stepper = BareStepper(cfg, "32")
    net = stepper.field.network
    torch.manual_seed(0)
    h, modulation = torch.randn(4, 64, net.channels), torch.randn(4, len(net.blocks), 2, net.channels)
    with torch.no_grad():
        return float((trunk_matmul(net, h, modulation) - trunk(net, h, modulation)).abs().max())


def count_flops(cfg, batch) -> tuple[int, int]:
    """Counted FLOPs of one bf16 training step (forward + backward) and of one query, eager."""
    stepper = BareStepper(cfg, "bf16")
    with torch.autocast("cpu", dtype=torch.bfloat16):
        train = counted_flops(lambda: stepper.objective.loss(stepper.field, batch).backward())
    planner, scene, s, g = query_setup(cfg)
    gen = torch.Generator().manual_seed(0)
    query = counted_flops(lambda: planner.sample(scene, s, g, num_samples=QUERY_SAMPLES, steps=QUERY_STEPS,
                                                 generator=gen, precision="bf16"))
    return train, query


def _torch_sdf_values(points, scene):
    with torch.no_grad():
        return sdf_and_grad(points, scene)


@contextlib.contextmanager
def local_geometry_impl(variant: str):
    """The torch sdf for the ``torch_sdf*`` variants, the library's kernel otherwise."""
    if not variant.startswith("torch_sdf"):
        yield
        return
    saved = local_geometry.sdf_and_grad_values
    local_geometry.sdf_and_grad_values = _torch_sdf_values
    try:
        yield
    finally:
        local_geometry.sdf_and_grad_values = saved


def timed(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def train_rows(cfg, variants, batches, warmup):
    steppers = {}
    first = {}
    for v in variants:
        steppers[v] = BareStepper(cfg, "bf16")
        apply_variant(steppers[v].field, v)
    times = {v: [] for v in variants}
    for i, b in enumerate(batches):
        for v in variants:
            with local_geometry_impl(v):
                t = steppers[v].step(b)
            if i == 0:
                first[v] = t
            elif i >= warmup:
                times[v].append(t)
    return times, first


def query_rows(cfg, variants, n, warmup=2):
    planners, gens, first = {}, {}, {}
    for v in variants:
        planner, scene, s, g = query_setup(cfg)
        apply_variant(planner.field, v)
        planners[v], gens[v] = planner, torch.Generator().manual_seed(0)
    times = {v: [] for v in variants}
    for i in range(n + warmup):
        for v in variants:
            with local_geometry_impl(v):
                t = timed(lambda: planners[v].sample(scene, s, g, num_samples=20, steps=8, generator=gens[v],
                                                     precision="bf16"))
            if i == 0:
                first[v] = t
            elif i >= warmup:
                times[v].append(t)
    return times, first


def summarize(kind, cell, scale, times, first, batch=None, flops=None, peak=None, baseline="eager"):
    base = times[baseline]
    out = []
    for v, t in times.items():
        ratio = statistics.median([a / b for a, b in zip(base, t)])
        r = {"kind": kind, "cell": cell, "scale": scale, "variant": v, "n": len(t),
             "median_ms": 1e3 * statistics.median(t), "speedup_vs_" + baseline: ratio,
             "first_call_s": first[v]}
        if batch:
            r["samples_per_s"] = batch / statistics.median(t)
        if flops and peak:
            r["gflop"], r["fraction_of_peak"] = flops / 1e9, flops / statistics.median(t) / peak
        out.append(r)
        print(f"{kind:<6}{cell:<15}{scale:<6}{v:<10}{r['median_ms']:>10.1f}{ratio:>9.2f}x"
              f"{first[v]:>10.1f}{r.get('samples_per_s', float('nan')):>10.0f}"
              f"{100 * r.get('fraction_of_peak', float('nan')):>9.1f}%", flush=True)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cells", nargs="+", default=["reduced", "reduced_local"])
    ap.add_argument("--scales", nargs="+", default=["cpu", "paper"])
    ap.add_argument("--paper-cells", nargs="+", default=["reduced"], help="cells run at the paper scale")
    ap.add_argument("--variants", nargs="+", default=["eager", "net", "trunk", "trunk_mm"])
    ap.add_argument("--baseline", default="eager", help="the variant the speedups are against")
    ap.add_argument("--batch", type=int, default=128)
    ap.add_argument("--steps", type=int, default=12)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--queries", type=int, default=12)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--peak", action="store_true", help="measure the bf16 matmul peak, report of-peak")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    if args.baseline not in args.variants:
        ap.error(f"--baseline {args.baseline} is not among --variants {args.variants}")
    torch.set_num_threads(args.threads)
    logging.getLogger("lightning.pytorch").setLevel(logging.ERROR)
    warnings.filterwarnings("ignore")
    load0 = os.getloadavg()
    print(f"{args.threads} thread(s), torch {torch.__version__}, load average at start "
          f"{' '.join(f'{x:.2f}' for x in load0)}", flush=True)
    peak = matmul_peak(2048, "bf16", 10) if args.peak else None
    if peak:
        print(f"bf16 2048^2 matmul at start: {peak / 1e9:.0f} GFLOP/s", flush=True)
    batches = make_batches(args.warmup + args.steps, args.batch)
    rows, t0 = [], time.time()
    print(f"{'kind':<6}{'cell':<15}{'scale':<6}{'variant':<10}{'median ms':>10}{'speedup':>10}"
          f"{'first s':>10}{'samp/s':>10}{'of peak':>10}", flush=True)
    for scale in args.scales:
        for cell in (args.cells if scale != "paper" else args.paper_cells):
            cfg = config_for(cell, scale)
            if "trunk_mm" in args.variants:
                print(f"  trunk_mm vs trunk, fp32, max abs diff: {check_matmul_trunk(cfg):.2e}", flush=True)
            ft = fq = None
            if peak:
                ft, fq = count_flops(cfg, batches[0])
            times, first = train_rows(cfg, args.variants, batches, args.warmup)
            rows += summarize("train", cell, scale, times, first, args.batch, ft, peak, args.baseline)
            times, first = query_rows(cfg, args.variants, args.queries)
            rows += summarize("query", cell, scale, times, first, None, fq, peak, args.baseline)
    peak_end = matmul_peak(2048, "bf16", 10) if args.peak else None
    if peak_end:
        print(f"bf16 2048^2 matmul at end: {peak_end / 1e9:.0f} GFLOP/s", flush=True)
    load1 = os.getloadavg()
    print(f"load average at end {' '.join(f'{x:.2f}' for x in load1)}; {time.time() - t0:.0f} s", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps({"threads": args.threads, "torch": torch.__version__,
                                               "load_start": load0, "load_end": load1, "rows": rows,
                                               "peak_gflop_per_s": [None if p is None else p / 1e9
                                                                    for p in (peak, peak_end)]},
                                              indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
