"""The README's main job on a small default, end to end on a CPU (about 10-15 minutes on 2 cores):

1. build a PointMass3D scene, print its statistics and the straight-line free rate on the
   500 held-out problems (the paper's calibration anchor, 15.6%);
2. evaluate the shipped CPU checkpoints on the same 500 problems: the best CPU planner
   (``best_cpu.ckpt``), then the paper's world / reduced pair trained with the adopted recipe
   (``world_recipe_cpu.ckpt`` / ``reduced_recipe_cpu.ckpt``), compared with the paired
   bootstrap over environments (the paper's headline);
3. generate the `quickstart` expert dataset (resumable), train a reduced-frame planner on it
   with the adopted recipe (``configs/recipe/cpu.yaml``) for a short budget, and evaluate it on
   a subset of held-out environments.

Each stage's files land under --out (default outputs/quickstart); rerunning skips finished work.
The numbers go to stdout, the commands each stage runs (``$ ...``) and where its files went to stderr.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from .main import OUTPUT_ROOT

DEFAULT_OUT = f"{OUTPUT_ROOT}/quickstart"


def _run(cmd: list[str]) -> None:
    print("$ " + " ".join(cmd[2:] if cmd[:2] == [sys.executable, "-m"] else cmd), file=sys.stderr, flush=True)
    sys.stdout.flush()                   # this stage's heading before the command's own output
    rc = subprocess.call(cmd)
    if rc != 0:
        raise ValueError(f"stage failed (exit {rc}): {' '.join(cmd)}")


def _straight_line(env: int) -> None:
    from ..benchmark import heldout_problems, make_scene, problems_hash
    from ..constants import ROBOT_RADIUS
    from ..geometry.compiled import min_sdf_along_paths

    scene = make_scene(env)
    print(f"scene {env}:", ", ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}"
                                     for k, v in scene.summary().items()))
    problems = heldout_problems()
    cache: dict = {}
    free = [min_sdf_along_paths(np.linspace(p.start, p.goal, 64),
                                cache.setdefault(p.env_index, make_scene(p.env_index))) >= ROBOT_RADIUS
            for p in problems]
    print(f"held-out problems: {len(problems)} (hash {problems_hash(problems)[:12]})")
    print(f"straight line free rate: {100 * np.mean(free):.1f}%  (paper: 15.6%)", flush=True)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m lit_symplan quickstart", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", type=int, default=257,
                    help="the environment whose scene statistics stage 1 prints (default 257, held out)")
    ap.add_argument("--out", default=DEFAULT_OUT,
                    help=f"output directory of every stage (default {DEFAULT_OUT})")
    ap.add_argument("--checkpoints", default=None,
                    help="where best_cpu.ckpt / world_recipe_cpu.ckpt / reduced_recipe_cpu.ckpt lie "
                         "(default: the package's shipped checkpoints)")
    ap.add_argument("--skip-train", action="store_true", help="stop after evaluating the shipped checkpoints")
    ap.add_argument("--epochs", type=int, default=2, help="training budget of stage 3")
    return ap


def main(argv=None, command: str = "quickstart") -> int:
    args = build_parser().parse_args(argv)
    if args.epochs < 1:
        raise ValueError(f"--epochs must be >= 1, got {args.epochs}")
    out = Path(args.out)
    py = [sys.executable, "-m", "lit_symplan"]

    print("== 1. benchmark ==")
    _straight_line(args.env)

    print("\n== 2. shipped checkpoints on the 500 held-out problems ==")
    from ..presets import CHECKPOINT_DIR
    ck = Path(args.checkpoints) if args.checkpoints else CHECKPOINT_DIR
    best = ck / "best_cpu.ckpt"
    if best.exists():
        if not (out / "best_cpu" / "metrics.json").exists():
            _run(py + ["evaluate", "--ckpt", str(best), "--out", str(out / "best_cpu"), "--cell", "best_cpu",
                       "--no-residual"])
        m = json.loads((out / "best_cpu" / "metrics.json").read_text())
        print(f"best_cpu: free {m['free']:.2f}%, best-of-20 {m['best_of_k']:.1f}% on the 500 held-out "
              "problems",
              flush=True)
    pair = {"world": ck / "world_recipe_cpu.ckpt", "reduced": ck / "reduced_recipe_cpu.ckpt"}
    missing = [str(p) for p in pair.values() if not p.exists()]
    if missing:
        print(f"skipped: {', '.join(missing)} not found", file=sys.stderr)
    else:
        for cell, p in pair.items():
            d = out / p.stem                                   # the checkpoint's name: no stale cache
            if not (d / "metrics.json").exists():
                _run(py + ["evaluate", "--ckpt", str(p), "--out", str(d), "--cell", cell, "--no-residual"])
            else:
                m = json.loads((d / "metrics.json").read_text())
                print(f"{cell}: free {m.get('free', float('nan')):.2f}% (cached in {d})")
        _run(py + ["compare", str(out / pair["reduced"].stem / "results.npz"),
                   str(out / pair["world"].stem / "results.npz")])

    if args.skip_train:
        return 0
    print("\n== 3. generate -> fit -> evaluate on the quickstart preset ==")
    data = out / "data"
    _run(py + ["generate", "--config", "configs/data/quickstart.yaml", "--out", str(data), "--workers", "2"])
    run_dir = out / "fit_reduced"
    ckpts = sorted(run_dir.rglob("last.ckpt"))
    if not ckpts:
        _run(py + ["fit", "--config", "configs/cells/reduced.yaml", "--config", "configs/scale/cpu.yaml",
                   "--config", "configs/recipe/cpu.yaml", f"--data.root={data}", "--data.train_envs=20",
                   "--data.val_envs=4",
                   f"--trainer.max_epochs={args.epochs}", f"--trainer.default_root_dir={run_dir}",
                   "--trainer.logger=lightning.pytorch.loggers.CSVLogger",
                   f"--trainer.logger.save_dir={run_dir}"])
        ckpts = sorted(run_dir.rglob("last.ckpt"))
    _run(py + ["evaluate", "--ckpt", str(ckpts[-1]), "--out", str(out / "fit_reduced_eval"),
               "--envs", "250-259", "--cell", "reduced", "--tag", "train_envs=20", "--no-residual"])
    print(f"\ndone: results under {out}; next: python -m lit_symplan report {out}/*/ --out {out}/report",
          file=sys.stderr)
    return 0
