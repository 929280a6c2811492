"""Where a rigid-body planner's loss goes, and what its samples do (RESULTS.md section 5).

    PYTHONPATH=. python benchmarks/rigid_diagnostics.py --ckpt <rigid ckpt> --data data/rigid_cpu60 \
        --results <its evaluate --out>/results.npz

--ckpt + --data: the flow-matching error per tangent coordinate (v, omega) on validation batches
of the dataset (the checkpoint's own objective, prior and times, seeded), beside the target's
mean square, and the share of the error that is rotation. --data alone also gives the expert
paths' rotation wander (total turn / the ends' distance), length and clearance. --results: the
samples' free rate, the free rate of their reference points alone as a sphere of 0.03, the share inside the
workspace, and their rotation wander.
"""
from __future__ import annotations

import argparse

import numpy as np
import torch

from lit_symplan.data.shards import load_shard
from lit_symplan.geometry.so3 import quat_angle
from lit_symplan.geometry.spaces import Euclidean3


def rotation_wander(x: np.ndarray) -> tuple[float, float]:
    """Pose paths (P, 64, 7) -> (median total turn in rad, median turn / the ends' distance)."""
    q = torch.as_tensor(x[..., 3:])
    turned = quat_angle(q[:, 1:], q[:, :-1]).sum(-1).numpy()
    direct = quat_angle(q[:, -1], q[:, 0]).numpy()
    return float(np.median(turned)), float(np.median(turned / np.maximum(direct, 1e-6)))


def loss_split(ckpt: str, root: str, batches: int) -> None:
    from lit_symplan import Planner
    from lit_symplan.data.datamodule import ExpertDataModule
    from lit_symplan.objectives.flow_matching import interior_mask
    planner = Planner.from_checkpoint(ckpt)
    obj, field = planner.objective, planner.field
    dm = ExpertDataModule(root, train_envs=60, val_envs=10, batch_size=128, num_workers=0)
    dm.setup("fit")
    gen = torch.Generator().manual_seed(0)
    err = tgt = 0.0
    n = 0
    with torch.no_grad():
        for i, batch in enumerate(dm.val_dataloader()):
            if i >= batches:
                break
            x1 = batch["paths"]
            x0 = obj.training_prior(batch, gen, planner.space)
            t = obj.sample_times(x1.shape[0], x1.dtype, gen)
            x_t, target = obj.sample_path(x0, x1, t, planner.space)
            v = field(x_t, t, batch["scene"], batch["start"], batch["goal"])
            w = interior_mask(x1.shape[1], x1.dtype, x1.device).reshape(1, -1, 1)
            norm = w.sum() * x1.shape[0]
            err = err + ((v - target) ** 2 * w).sum((0, 1)) / norm
            tgt = tgt + (target ** 2 * w).sum((0, 1)) / norm
            n += 1
    err, tgt = (err / n).numpy(), (tgt / n).numpy()
    print(f"error per coordinate (v, omega):       {np.round(err, 4)}")
    print(f"target mean square per coordinate:     {np.round(tgt, 3)}")
    print(f"rotation's share of the error: {100 * err[3:].sum() / err.sum():.0f}%")


def data_wander(root: str) -> None:
    paths = [np.asarray(load_shard(f"{root}/env_{e:04d}.npz")["paths_pose"]).reshape(-1, 64, 7)
             for e in range(0, 60, 6)]
    x = np.concatenate(paths)
    turned, ratio = rotation_wander(x)
    travel = np.linalg.norm(np.diff(x[..., :3], axis=1), axis=-1).sum(-1)
    line = np.maximum(np.linalg.norm(x[:, -1, :3] - x[:, 0, :3], axis=-1), 1e-9)
    print(f"expert paths (envs 0, 6, ..., 54): turned {turned:.2f} rad, {ratio:.2f}x the ends' distance; "
          f"centre path {np.median(travel / line):.3f}x the straight line (medians of {len(x)} paths)")


def data_clearance(root: str) -> None:
    """How close the expert's paths pass to the scene: every fourth path of envs 0, 12, ..., 48."""
    from lit_symplan.benchmark.scenes import make_scene
    from lit_symplan.constants import SPACING
    from lit_symplan.geometry.pose_collision import pose_clearance
    c = []
    for e in range(0, 60, 12):
        scene = make_scene(e)
        paths = np.asarray(load_shard(f"{root}/env_{e:04d}.npz")["paths_pose"]).reshape(-1, 64, 7)
        c += [pose_clearance(p, scene, SPACING) for p in paths[::4]]
    c = np.array(c)
    print(f"expert paths' clearance (envs 0, 12, ..., 48, every 4th path, dense check): "
          f"median {np.median(c):.4f}, {100 * np.mean(c < 0.01):.0f}% pass within 0.01")


def sample_stats(results: str) -> None:
    from lit_symplan.eval.results import load_results, results_scene
    d = load_results(results)
    x = np.asarray(d["samples"])
    Q, K = x.shape[:2]
    flat = x.reshape(Q * K, 64, 7)
    env = np.repeat(np.asarray(d["query_env"]), K)
    body = np.asarray(d["clearance"]).reshape(-1)
    centre = Euclidean3().clearance(flat[..., :3], env, results_scene(d), rho=0.03)
    inside = np.all(np.abs(flat[..., :3]) <= 1.0, axis=(1, 2))
    turned, ratio = rotation_wander(flat)
    print(f"samples: body free {100 * np.mean(body >= 0):.2f}%, centres free (0.03 sphere) "
          f"{100 * np.mean(centre >= 0):.2f}%, inside the workspace {100 * inside.mean():.1f}%, "
          f"turned {turned:.2f} rad ({ratio:.2f}x the ends' distance)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ckpt", help="a rigid checkpoint (with --data: the loss split)")
    ap.add_argument("--data", help="its pose dataset (data/rigid_cpu60)")
    ap.add_argument("--results", help="its evaluate results.npz (the sample statistics)")
    ap.add_argument("--batches", type=int, default=6, help="validation batches for the loss split")
    a = ap.parse_args()
    if not (a.data or a.results):
        ap.error("give --data (and --ckpt) and/or --results")
    torch.set_num_threads(1)
    if a.data:
        data_wander(a.data)
        data_clearance(a.data)
        if a.ckpt:
            loss_split(a.ckpt, a.data, a.batches)
    if a.results:
        sample_stats(a.results)


if __name__ == "__main__":
    main()
