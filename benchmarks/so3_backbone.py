"""The world-frame SO(3) backbone beside the plain trunk: parameters and time per training step.

    python benchmarks/so3_backbone.py [--batch 128] [--steps 12] [--threads 1] [--json out.json]

Each cell (configs/cells/<cell>.yaml at configs/scale/cpu.yaml, the recipe's sizes) is built as
``fit`` builds it; one training step is the field's forward on a batch of B = 128 paths of 64
waypoints in random problems with the benchmark's clutter (20 spheres, 20 turned boxes), a mean
squared loss, backward and an AdamW step. The cells run in lockstep, one step each in turn, so
machine load falls on all of them alike; the result is each cell's median step time and its
ratio to the plain cell of the same row, median over steps of the per-step ratios.
"""
from __future__ import annotations

import argparse
import json
import platform
import statistics
import time

import torch

from lit_symplan.constants import N_BOXES, N_SPHERES
from lit_symplan.frames.equivariance import random_task
from lit_symplan.lightning import build_module, model_config_from_files
from lit_symplan.lightning.config import CONFIG_DIR
from lit_symplan.models import count_parameters

PAIRS = [("world", "world_equivariant"), ("world_local", "world_equivariant_local")]


def build(cell: str):
    cfg = model_config_from_files([CONFIG_DIR / "cells" / f"{cell}.yaml", CONFIG_DIR / "scale" / "cpu.yaml"])
    return build_module(cfg, origin=cell).field


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=128)
    ap.add_argument("--steps", type=int, default=12)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    torch.set_num_threads(a.threads)
    task = random_task(torch.Generator().manual_seed(0), batch=a.batch, n_spheres=N_SPHERES, n_boxes=N_BOXES,
                       dtype=torch.float32)
    out = {"cpu": platform.processor() or platform.machine(), "threads": a.threads, "batch": a.batch,
           "rows": []}
    for plain, equi in PAIRS:
        fields = {c: build(c) for c in (plain, equi)}
        opts = {c: torch.optim.AdamW(f.parameters(), lr=1e-4) for c, f in fields.items()}
        times: dict[str, list[float]] = {c: [] for c in fields}
        for step in range(a.steps + 2):
            for c, f in fields.items():
                t0 = time.perf_counter()
                v = f(task["x"], task["t"], task["scene"], task["start"], task["goal"])
                loss = (v ** 2).mean()
                opts[c].zero_grad()
                loss.backward()
                opts[c].step()
                if step >= 2:                      # the first two: warm-up (allocations, e3nn's codegen)
                    times[c].append(time.perf_counter() - t0)
        ratio = statistics.median(e / p for e, p in zip(times[equi], times[plain]))
        row = {"plain": plain, "equivariant": equi,
               "params_plain": count_parameters(fields[plain]),
               "params_equivariant": count_parameters(fields[equi]),
               "step_s_plain": statistics.median(times[plain]),
               "step_s_equivariant": statistics.median(times[equi]), "time_ratio": ratio}
        out["rows"].append(row)
        print(f"{equi}: {row['params_equivariant']:,} parameters ({plain}: {row['params_plain']:,}); "
              f"step {row['step_s_equivariant']:.3f} s against {row['step_s_plain']:.3f} s, "
              f"ratio {ratio:.2f}",
              flush=True)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(out, fh, indent=1)
    return out


if __name__ == "__main__":
    main()
