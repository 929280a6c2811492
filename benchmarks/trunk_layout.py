"""The plain trunk as the paper writes it against the trunk as shipped, one run.

    python benchmarks/trunk_layout.py [--repeats 7] [--threads 1] [--json out.json]

"As written" is ``lit_symplan.models.tcn.textbook_forward``: (B, C, N) features, every convolution
an ``nn.Conv1d`` (oneDNN's NCW kernels), each block's GroupNorm (with its affine) followed by FiLM's
product and sum, FiLM's projection of z block by block. "Shipped" is ``tcn.network_forward``: the
features as rows (B, N, C) with channels-last convolutions and one matrix product per 1x1
convolution (``models/rows.py``), the norms' affines folded into FiLM for all blocks at once, and
FiLM's projections split into a time part and a query-and-scene part computed once per sampling
call. Same parameters, same inputs; the two are swapped in place and timed alternately, so they
share the machine's state, and each row reports the ratio and the largest difference of their
outputs. Rows:

  * the ``cpu`` reduced_local network after its encoder (``network_forward``) at 100 rows;
  * ``Planner.sample`` on ``checkpoints/best_cpu.ckpt``, one held-out query, 20 samples x 8 steps;
  * ``Planner.sample_batch`` on ``checkpoints/fast_cpu.ckpt``, 50 queries x 2 samples x 2 steps
    (the fast hybrid's learned stage in blocks of 50);
  * one training step (loss, backward, AdamW) of the ``cpu``-size reduced_local network, batch 128.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import platform
import statistics
import time
from pathlib import Path

import numpy as np
import torch

from lit_symplan.benchmark import heldout_problems, make_scene
from lit_symplan.geometry import Scene
from lit_symplan.models import tcn
from lit_symplan.planner import Planner

ROOT = Path(__file__).resolve().parents[1]


@contextlib.contextmanager
def as_written():
    """The trunk in its textbook form (``tcn.textbook_forward``)."""
    saved = tcn.network_forward
    tcn.network_forward = tcn.textbook_forward
    try:
        yield
    finally:
        tcn.network_forward = saved


def alternate(fn, repeats: int) -> dict:
    """Best times of ``fn`` as written and as shipped, interleaved; and their outputs' largest gap.

    Each call is timed twice: wall clock, and this thread's CPU time (``time.thread_time``),
    which leaves out the time the scheduler gives to other processes on a shared machine (it
    still includes what they cost us in caches and memory bandwidth)."""
    times = {(v, c): [] for v in ("as_written", "shipped") for c in ("wall", "cpu")}
    outs = {}
    for _ in range(repeats):
        for name in ("as_written", "shipped"):
            with as_written() if name == "as_written" else contextlib.nullcontext():
                fn()                                                       # warm this variant
                t0, c0 = time.perf_counter(), time.thread_time()
                outs[name] = fn()
                times[name, "cpu"].append(time.thread_time() - c0)
                times[name, "wall"].append(time.perf_counter() - t0)
    best = {k: min(v) for k, v in times.items()}
    row = {"max_abs_diff": float((outs["as_written"] - outs["shipped"]).abs().max())}
    for c in ("wall", "cpu"):
        row[f"as_written_{c}_ms"] = 1e3 * best["as_written", c]
        row[f"shipped_{c}_ms"] = 1e3 * best["shipped", c]
        row[f"{c}_speedup"] = best["as_written", c] / best["shipped", c]
        row[f"{c}_median_speedup"] = (statistics.median(times["as_written", c])
                                      / statistics.median(times["shipped", c]))
    return row


def single_query():
    planner = Planner.from_checkpoint(ROOT / "checkpoints" / "best_cpu.ckpt", precision="32")
    p = heldout_problems()[0]
    scene, s, g = make_scene(p.env_index), np.asarray(p.start), np.asarray(p.goal)
    return lambda: planner.sample(scene, s, g, num_samples=20, steps=8,
                                  generator=torch.Generator().manual_seed(0))


def batched_queries(n: int = 50):
    planner = Planner.from_checkpoint(ROOT / "checkpoints" / "fast_cpu.ckpt", precision="32")
    probs = heldout_problems()[:n]
    scenes = Scene.stack([make_scene(p.env_index) for p in probs])
    s = np.stack([p.start for p in probs])
    g = np.stack([p.goal for p in probs])
    return lambda: planner.sample_batch(scenes, s, g, num_samples=2, steps=2,
                                        generator=torch.Generator().manual_seed(0))


def trunk_after_encoder(rows: int = 100):
    """The ``cpu`` reduced_local network after its encoder (features, FiLM, blocks, head), ``rows`` rows."""
    torch.manual_seed(0)
    from train_throughput import config_for, fresh_module
    field = fresh_module(config_for("reduced_local", "cpu")).field
    p = heldout_problems()[0]
    sc = make_scene(p.env_index).to_torch(torch.float32).repeat(rows)
    s = torch.as_tensor(p.start, dtype=torch.float32).expand(rows, 3)
    g = torch.as_tensor(p.goal, dtype=torch.float32).expand(rows, 3)
    x_f, scene_f, cond = field.frame.to_frame(torch.randn(rows, 64, 3), sc, s, g)
    code = field.network.encode(scene_f, cond)
    t = torch.rand(rows)

    @torch.inference_mode()
    def run():
        return tcn.network_forward(field.network, x_f, t, scene_f, cond, code)

    return run


def training_step(batch_size: int = 128):
    from train_throughput import config_for, fresh_module, make_batches
    module = fresh_module(config_for("reduced_local", "cpu"))
    field, objective = module.field, module.objective
    opt = torch.optim.AdamW(field.parameters(), lr=1e-4)
    batch = make_batches(1, batch_size)[0]
    start = {k: v.clone() for k, v in field.state_dict().items()}
    field.train()

    def step():
        field.load_state_dict(start)                    # every call the same step from the same weights
        torch.manual_seed(0)
        loss = objective.loss(field, batch)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        grad = torch.cat([p.grad.flatten() for p in field.parameters() if p.grad is not None])
        opt.step()
        return grad

    return step


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    rows = {}
    for name, make in (("network after encoder, 100 rows", trunk_after_encoder),
                       ("query best_cpu 20x8", single_query),
                       ("50 queries fast_cpu 2x2", batched_queries),
                       ("train step cpu reduced_local b128", training_step)):
        rows[name] = alternate(make(), args.repeats)
        r = rows[name]
        print(f"{name:34s} " + "   ".join(
            f"{c}: as written {r[f'as_written_{c}_ms']:7.1f} ms, shipped {r[f'shipped_{c}_ms']:7.1f} ms, "
            f"{r[f'{c}_speedup']:.2f}x (medians {r[f'{c}_median_speedup']:.2f}x)" for c in ("wall", "cpu"))
            + f"   max |diff| {r['max_abs_diff']:.1e}", flush=True)
    print(f"cpu: {platform.processor() or platform.machine()}, threads {args.threads}, fp32, "
          f"torch {torch.__version__}")
    if args.json:
        Path(args.json).write_text(json.dumps({"threads": args.threads, "rows": rows}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
