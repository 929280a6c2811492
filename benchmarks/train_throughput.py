"""Training and inference throughput of a cell, through Lightning and through a bare loop.

    python benchmarks/train_throughput.py [--cell reduced] [--scales paper cpu] [--precisions 32 bf16]
                                          [--batch 128] [--steps 15] [--warmup 3] [--queries 20]
                                          [--repeats 2] [--threads 2] [--json out.json]

For each scale (network size, configs/scale/<s>.yaml) and precision it reports
  * training samples/s of ``Trainer.fit`` on the ``PlannerModule`` (AdamW + schedule, gradient
    clipping, EMA callback: exactly what ``fit`` runs) and of a bare PyTorch loop doing the same
    work on a copy of the same network, initialisation and batches, run alternately step by
    step in the same process (``lockstep_step_times``); Lightning's overhead is the median of
    the per-step time ratios minus one (the bar: under 5%);
  * inference: milliseconds per query and queries/s for one query = 20 samples x 8 Euler steps,
    through ``Planner.sample(..., precision=...)`` and through the bare ``objective.sample(field, ...)``
    under autocast;
  * the ``ExpertDataModule`` loader alone (samples/s), to show the data is not the bottleneck.
bf16 is ``torch.autocast`` (Lightning's ``bf16-mixed``); weights stay float32. Step times are
medians over ``--repeats`` runs (other processes share this machine); rates are batch /
median step time. Batches are
prebuilt in memory from real PointMass3D scenes and detour paths, so both loops see identical
inputs and neither pays for data loading.
"""
from __future__ import annotations

import argparse
import json
import logging
import os
import platform
import statistics
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import torch

from lit_symplan.benchmark import heldout_problems, make_scene, training_pairs
from lit_symplan.constants import N_WAYPOINTS
from lit_symplan.data.shards import save_shard, shard_name
from lit_symplan.geometry import Scene
from lit_symplan.geometry.scene import SCENE_KEYS
from lit_symplan.lightning import EMAWarmupAverage, build_module, model_config_from_files
from lit_symplan.lightning.config import CONFIG_DIR
from lit_symplan.planner import Planner

ENVS = tuple(range(8))


def detour_paths(start, goal, m, rng):
    """(P, m, 64, 3): straight line plus a random sine bump normal to g - s."""
    tau = np.linspace(0.0, 1.0, N_WAYPOINTS)[:, None]
    out = np.empty((len(start), m, N_WAYPOINTS, 3))
    for p, (s, g) in enumerate(zip(start, goal)):
        for j in range(m):
            n = rng.normal(size=3)
            out[p, j] = s + tau * (g - s) + rng.uniform(0, 0.3) * np.sin(np.pi * tau) * n
            out[p, j, 0], out[p, j, -1] = s, g
    return out


def make_batches(n: int, batch: int, seed: int = 0) -> list[dict]:
    """n training batches in the DataModule's layout (float32, padded batched scene)."""
    rng = np.random.default_rng(seed)
    scenes = Scene.stack([make_scene(e) for e in ENVS]).to_torch(torch.float32)
    pairs = [training_pairs(e, 16) for e in ENVS]
    out = []
    for _ in range(n):
        env = rng.integers(0, len(ENVS), batch)
        k = rng.integers(0, 16, batch)
        s = np.stack([pairs[e][0][i] for e, i in zip(env, k)])
        g = np.stack([pairs[e][1][i] for e, i in zip(env, k)])
        paths = torch.as_tensor(detour_paths(s, g, 1, rng)[:, 0], dtype=torch.float32)
        idx = torch.as_tensor(env)
        sc = Scene(**{f: getattr(scenes, f)[idx] for f in SCENE_KEYS},
                   sphere_count=scenes.sphere_count[idx], box_count=scenes.box_count[idx])
        out.append({"paths": paths, "start": paths[:, 0].clone(), "goal": paths[:, -1].clone(), "scene": sc,
                    "env_index": idx})
    return out


def config_for(cell: str, scale: str) -> dict:
    return model_config_from_files([CONFIG_DIR / "cells" / f"{cell}.yaml",
                                    CONFIG_DIR / "scale" / f"{scale}.yaml"])


def fresh_module(cfg: dict, seed: int = 0):
    torch.manual_seed(seed)
    return build_module(cfg)


# ------------------------------------------------------------------------------- training
class BareStepper:
    """The same work as PlannerModule + Trainer, by hand: loss, backward, clip, AdamW, schedule, EMA."""

    def __init__(self, cfg, precision: str):
        module = fresh_module(cfg)
        self.field, self.objective = module.field, module.objective
        opt_cfg = module.configure_optimizers()
        self.opt, self.sched = opt_cfg["optimizer"], opt_cfg["lr_scheduler"]["scheduler"]
        self.ema = torch.optim.swa_utils.AveragedModel(
            self.field, multi_avg_fn=EMAWarmupAverage(module.hparams.ema_decay), use_buffers=True)
        self.bf16 = precision == "bf16"
        self.field.train()

    def step(self, batch) -> float:
        t0 = time.perf_counter()
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=self.bf16):
            loss = self.objective.loss(self.field, batch)
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(self.field.parameters(), 1.0)
        self.opt.step()
        self.sched.step()
        self.ema.update_parameters(self.field)
        return time.perf_counter() - t0


def lockstep_step_times(cfg, batches, precision: str) -> tuple[list[float], list[float]]:
    """Per-step times of Trainer.fit and of the bare loop, run alternately step by step.

    A callback runs one bare step (on its own copy of the network, same init and batch) at the
    start of every Lightning batch, then stamps; Lightning's step i is the time from that stamp
    to the next batch's start (everything the loop does: fetch, hooks, logging, optimizer,
    clipping, scheduler, EMA). Adjacent steps see the same machine load, so their ratio is a
    fair overhead even while other processes share the CPU.
    """
    import lightning.pytorch as pl
    bare = BareStepper(cfg, precision)

    class Lockstep(pl.Callback):
        def __init__(self):
            self.enter, self.stamp, self.bare = [], [], []

        def on_train_batch_start(self, trainer, pl_module, batch, batch_idx):
            self.enter.append(time.perf_counter())
            self.bare.append(bare.step(batch))
            self.stamp.append(time.perf_counter())

    lock = Lockstep()
    module = fresh_module(cfg)
    trainer = pl.Trainer(max_steps=len(batches), precision="bf16-mixed" if precision == "bf16" else "32-true",
                         gradient_clip_val=1.0, logger=False, enable_checkpointing=False,
                         enable_progress_bar=False, enable_model_summary=False, limit_val_batches=0,
                         num_sanity_val_steps=0, callbacks=[lock], accelerator="cpu", devices=1)
    loader = torch.utils.data.DataLoader(batches, batch_size=None, shuffle=False)
    trainer.fit(module, train_dataloaders=loader)
    light = [e - s for s, e in zip(lock.stamp[:-1], lock.enter[1:])]
    return light, lock.bare[:-1]


# ------------------------------------------------------------------------------- inference
def query_times(fn, n: int, warmup: int = 2) -> list[float]:
    for _ in range(warmup):
        fn()
    t = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        t.append(time.perf_counter() - t0)
    return t


def query_setup(cfg):
    """A fresh planner of ``cfg`` and one real query (scene, start, goal): held-out problem 0,
    whose endpoints are free (``Planner.sample`` checks them)."""
    planner = Planner.from_module(fresh_module(cfg))
    problem = heldout_problems()[0]
    return planner, make_scene(problem.env_index), np.asarray(problem.start), np.asarray(problem.goal)


def inference(cfg, precision: str, n: int, samples: int = 20, steps: int = 8) -> dict:
    planner, scene, s, g = query_setup(cfg)
    bf16 = precision == "bf16"
    gen = torch.Generator().manual_seed(0)

    def via_planner():
        planner.sample(scene, s, g, num_samples=samples, steps=steps, generator=gen, precision=precision)

    sc = scene.to_torch(torch.float32).repeat(samples)
    st = torch.as_tensor(s, dtype=torch.float32).expand(samples, 3)
    gt = torch.as_tensor(g, dtype=torch.float32).expand(samples, 3)

    @torch.no_grad()
    def bare():
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
            planner.objective.sample(planner.field, sc, st, gt, steps=steps, generator=gen)

    tp, tb = statistics.median(query_times(via_planner, n)), statistics.median(query_times(bare, n))
    return {"ms_per_query_planner": 1e3 * tp, "ms_per_query_bare": 1e3 * tb, "queries_per_s_planner": 1 / tp,
            "queries_per_s_bare": 1 / tb}


def loader_rate(batch: int, n_batches: int) -> float:
    from lit_symplan.data import ExpertDataModule
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        for e in (0, 1, 2, 248):
            s, g = training_pairs(e, 16)
            save_shard(root / shard_name(e), make_scene(e), s, g, detour_paths(s, g, 8, rng), env_index=e)
        dm = ExpertDataModule(str(root), train_envs=3, val_envs=1, batch_size=batch)
        dm.setup("fit")
        it, t0, seen = iter(dm.train_dataloader()), time.perf_counter(), 0
        for _ in range(n_batches):
            try:
                seen += next(it)["paths"].shape[0]
            except StopIteration:
                it = iter(dm.train_dataloader())
        return seen / (time.perf_counter() - t0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cell", default="reduced")
    ap.add_argument("--scales", nargs="+", default=["paper", "cpu"], choices=["tiny", "cpu", "paper"])
    ap.add_argument("--precisions", nargs="+", default=["32", "bf16"], choices=["32", "bf16"])
    ap.add_argument("--batch", type=int, default=128)
    ap.add_argument("--steps", type=int, default=15, help="timed training steps per run")
    ap.add_argument("--warmup", type=int, default=3, help="untimed training steps per run")
    ap.add_argument("--queries", type=int, default=20, help="timed inference queries")
    ap.add_argument("--repeats", type=int, default=2, help="lockstep runs per setting")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    os.environ.setdefault("WANDB_MODE", "offline")
    logging.getLogger("lightning.pytorch").setLevel(logging.ERROR)
    warnings.filterwarnings("ignore")
    batches = make_batches(args.warmup + args.steps + 1, args.batch)
    results = {"machine": {"cpu": platform.processor() or platform.machine(), "threads": args.threads,
                           "torch": torch.__version__, "cores": os.cpu_count()},
               "cell": args.cell, "batch": args.batch, "runs": []}
    print(f"cell {args.cell}, batch {args.batch}, {args.threads} threads, torch {torch.__version__}")
    print(f"{'scale':<6}{'prec':>5}{'params':>10}{'L samp/s':>10}{'bare samp/s':>12}{'L overhead':>11}"
          f"{'ms/query':>10}{'bare ms/q':>10}{'query/s':>9}")
    for scale in args.scales:
        cfg = config_for(args.cell, scale)
        n_params = sum(p.numel() for p in fresh_module(cfg).field.parameters())
        for prec in args.precisions:
            lt, bt = [], []
            for _ in range(args.repeats):
                a, b = lockstep_step_times(cfg, batches, prec)
                lt += a[args.warmup:]
                bt += b[args.warmup:]
            lm, bm = statistics.median(lt), statistics.median(bt)
            ratio = statistics.median([a / b for a, b in zip(lt, bt)])
            inf = inference(cfg, prec, args.queries)
            row = {"scale": scale, "precision": prec, "params": n_params,
                   "lightning_samples_per_s": args.batch / lm, "bare_samples_per_s": args.batch / bm,
                   "lightning_overhead": ratio - 1.0, "lightning_step_s": lm, "bare_step_s": bm, **inf}
            results["runs"].append(row)
            print(f"{scale:<6}{prec:>5}{n_params:>10,}{row['lightning_samples_per_s']:>10.0f}"
                  f"{row['bare_samples_per_s']:>12.0f}{100 * row['lightning_overhead']:>10.1f}%"
                  f"{inf['ms_per_query_planner']:>10.1f}{inf['ms_per_query_bare']:>10.1f}"
                  f"{inf['queries_per_s_planner']:>9.1f}")
    rate = loader_rate(args.batch, 20)
    results["datamodule_samples_per_s"] = rate
    print(f"ExpertDataModule loader alone (num_workers=0): {rate:,.0f} samples/s")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
