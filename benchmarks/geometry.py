"""Throughput of the geometry layer beside the machine's own limits.

    python benchmarks/geometry.py [--points 100000] [--paths 1000] [--threads 1 2] [--json out.json]

Prints, for each thread count, points/s of the batched sdf (torch CPU float64/float32 and the
numba kernel) and resampled-trajectory collision checks/s (torch ``path_clearance`` and numba
``paths_min_sdf``), beside the measured float64 matmul FLOP rate and memory copy bandwidth,
so the ratio to the limit is visible. The sdf is compute-bound: per point it does about
``FLOPS_PER_POINT`` floating-point operations on 24 bytes of input, so the FLOP ratio is the
meaningful one; the bandwidth column shows how far from memory-bound it is.

Timings are best of ``--repeat`` runs (the minimum filters out noise from other processes on
a shared machine), with the thread counts interleaved inside each repeat so that load which
drifts during the run does not favour one count; the load average is printed beside them.
A scene is PointMass3D env 250 (20 spheres + 20 boxes); paths are the
straight lines of held-out problems bent by a random smooth offset (64 waypoints).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import time

import numba
import numpy as np
import torch

from lit_symplan.benchmark import heldout_problems, make_scene
from lit_symplan.constants import SPACING
from lit_symplan.geometry import compiled, path_clearance, resample_paths_padded, sdf

# Operation count per (point, primitive), sqrt/abs/max counted as one flop each:
#   sphere: 3 sub + 3 mul + 2 add + sqrt + sub                                      = 10
#   box:    3 sub + 9 mul + 6 add (R^T d) + 3 abs + 3 sub + 3 max + 3 mul + 2 add
#           + sqrt + 2 max + min + add                                               = 37
FLOPS_SPHERE, FLOPS_BOX = 10, 37


def best_time(fn, repeat: int) -> float:
    fn()                                             # warm up (JIT, allocator)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def set_threads(n: int) -> None:
    """The same thread count for torch (intra-op) and numba (capped at its pool size)."""
    torch.set_num_threads(n)
    numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))


def copy_gbps(repeat: int, mbytes: int = 256) -> float:
    """Single-stream memory bandwidth: bytes read + written by a large numpy copy."""
    src = np.ones(mbytes * 2 ** 20 // 8)
    dst = np.empty_like(src)
    return 2 * src.nbytes / best_time(lambda: np.copyto(dst, src), repeat) / 1e9


def bent_paths(n_paths: int, rng: np.random.Generator) -> np.ndarray:
    """(n_paths, 64, 3): held-out straight lines plus a smooth random bend."""
    probs = heldout_problems(envs=[250], pairs=10)
    s, g = np.stack([p.start for p in probs]), np.stack([p.goal for p in probs])
    idx = rng.integers(0, len(probs), n_paths)
    lam = np.linspace(0, 1, 64)[None, :, None]
    bend = np.sin(np.pi * lam) * rng.normal(0, 0.2, (n_paths, 1, 3))
    return s[idx, None] + lam * (g - s)[idx, None] + bend


def run(args) -> dict:
    scene = make_scene(250)
    arrs = compiled.scene_arrays(scene)
    rng = np.random.default_rng(0)
    pts = rng.uniform(-1, 1, (args.points, 3))
    paths = bent_paths(args.paths, rng)
    n_samples = int(resample_paths_padded(torch.from_numpy(paths), SPACING).shape[1])   # padded count
    n_distinct = int(sum(1 + np.ceil(np.linalg.norm(np.diff(p, axis=0), axis=-1) / SPACING).sum()
                         for p in paths))
    flops_per_point = scene.n_spheres * FLOPS_SPHERE + scene.n_boxes * FLOPS_BOX
    pts_t64 = torch.from_numpy(pts)
    pts_t32 = pts_t64.float()
    sc64, sc32 = scene.to_torch(torch.float64), scene.to_torch(torch.float32)
    paths_t = torch.from_numpy(paths)
    chunk = 20000                                    # keeps torch's (P, 20, 3) temporaries in cache-ish sizes

    def torch_sdf(p, sc):
        return lambda: [sdf(p[i:i + chunk], sc) for i in range(0, len(p), chunk)]

    a, b = torch.randn(1024, 1024, dtype=torch.float64), torch.randn(1024, 1024, dtype=torch.float64)
    jobs = {   # name -> (work units per call, call)
        "matmul": (2 * 1024 ** 3, lambda: a @ b),
        "sdf_torch64": (args.points, torch_sdf(pts_t64, sc64)),
        "sdf_torch32": (args.points, torch_sdf(pts_t32, sc32)),
        "sdf_numba": (args.points, lambda: compiled.sdf_points(pts, *arrs)),
        "paths_torch": (args.paths, lambda: path_clearance(paths_t, sc64)),
        "paths_numba": (args.paths, lambda: compiled.paths_min_sdf(paths, SPACING, *arrs)),
    }
    out = {"machine": {"platform": platform.platform(), "processor": platform.processor(),
                       "cpu_count": os.cpu_count(), "torch": torch.__version__, "numba": numba.__version__},
           "points": args.points, "paths": args.paths, "samples_per_path_distinct": n_distinct / args.paths,
           "samples_per_path_padded": n_samples, "flops_per_point": flops_per_point,
           "load_average_before": os.getloadavg(),
           "copy_GBps": copy_gbps(args.repeat, args.copy_mb), "by_threads": {}}
    best = {th: {} for th in args.threads}
    for name, (_, fn) in jobs.items():
        fn()                                         # warm up (JIT, allocator)
        # interleave the thread counts within each repeat, so a change in the machine's load
        # during the run hits every count alike; keep the best time of each
        for _ in range(args.repeat):
            for th in args.threads:
                set_threads(th)
                t0 = time.perf_counter()
                fn()
                dt = time.perf_counter() - t0
                best[th][name] = min(best[th].get(name, float("inf")), dt)
    for th in args.threads:
        set_threads(th)
        work = {k: v[0] for k, v in jobs.items()}
        r = {"numba_threads": numba.get_num_threads(),
             "matmul_GFLOPs": work["matmul"] / best[th]["matmul"] / 1e9}
        for k in ("sdf_torch64", "sdf_torch32", "sdf_numba"):
            r[k + "_pts_s"] = work[k] / best[th][k]
            r[k + "_GFLOPs"] = r[k + "_pts_s"] * flops_per_point / 1e9
            r[k + "_GBps"] = r[k + "_pts_s"] * 32 / 1e9          # 24 B in + 8 B out per point
        r["paths_torch_s"] = work["paths_torch"] / best[th]["paths_torch"]
        r["paths_numba_s"] = work["paths_numba"] / best[th]["paths_numba"]
        out["by_threads"][th] = r
    out["load_average_after"] = os.getloadavg()
    return out


def fmt_load(load) -> str:
    return "/".join(f"{x:.1f}" for x in load)


def report(res: dict) -> str:
    lines = [f"machine: {res['machine']['platform']}, {res['machine']['cpu_count']} logical CPUs, "
             f"torch {res['machine']['torch']}, numba {res['machine']['numba']}",
             f"memory copy bandwidth (1 stream): {res['copy_GBps']:.1f} GB/s; sdf cost: "
             f"{res['flops_per_point']} flop per point (20 spheres + 20 boxes)",
             f"load average (1, 5, 15 min) before {fmt_load(res['load_average_before'])}, after "
             f"{fmt_load(res['load_average_after'])}: above the CPU count, other processes share the cores",
             f"paths: 64 waypoints, {res['samples_per_path_distinct']:.0f} resampled points per path "
             f"(torch pads to {res['samples_per_path_padded']})", ""]
    hdr = f"{'threads':>7} {'what':<22} {'rate':>14} {'GFLOP/s':>8} {'of peak':>8} {'GB/s':>6} {'of bw':>6}"
    lines.append(hdr)
    lines.append("-" * len(hdr))
    for th, r in res["by_threads"].items():
        peak = r["matmul_GFLOPs"]
        lines.append(f"{th:>7} {'matmul f64 (peak)':<22} {'':>14} {peak:8.1f} {'100%':>8}")
        for k, name in (("sdf_torch64", "sdf torch f64"), ("sdf_torch32", "sdf torch f32"),
                        ("sdf_numba", "sdf numba f64")):
            lines.append(f"{th:>7} {name:<22} {r[k + '_pts_s']:10.3g} pt/s {r[k + '_GFLOPs']:8.2f} "
                         f"{100 * r[k + '_GFLOPs'] / peak:7.1f}% {r[k + '_GBps']:6.2f} "
                         f"{100 * r[k + '_GBps'] / res['copy_GBps']:5.1f}%")
        for k, name in (("paths_torch_s", "path check torch"), ("paths_numba_s", "path check numba")):
            pts_s = r[k] * res["samples_per_path_distinct"]
            gf = pts_s * res["flops_per_point"] / 1e9
            lines.append(f"{th:>7} {name:<22} {r[k]:8.3g} path/s {gf:8.2f} {100 * gf / peak:7.1f}%")
    ths = list(res["by_threads"])
    if len(ths) >= 2:
        a, b = res["by_threads"][ths[0]], res["by_threads"][ths[-1]]
        lines.append("")
        lines.append(f"speed-up {ths[0]} -> {ths[-1]} threads: numba sdf "
                     f"x{b['sdf_numba_pts_s'] / a['sdf_numba_pts_s']:.2f}, "
                     f"numba paths x{b['paths_numba_s'] / a['paths_numba_s']:.2f}, "
                     f"torch sdf f64 x{b['sdf_torch64_pts_s'] / a['sdf_torch64_pts_s']:.2f}, "
                     f"matmul x{b['matmul_GFLOPs'] / a['matmul_GFLOPs']:.2f} "
                     f"(numba threads used: {a['numba_threads']} -> {b['numba_threads']})")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--paths", type=int, default=1000)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--copy-mb", type=int, default=256, help="array size for the bandwidth probe")
    ap.add_argument("--json", default=None, help="also write the raw numbers here")
    args = ap.parse_args(argv)
    if args.points <= 0 or args.paths <= 0 or min(args.threads) < 1 or args.repeat < 1 or args.copy_mb < 1:
        ap.error("--points, --paths, --threads, --repeat and --copy-mb must be positive")
    res = run(args)
    print(report(res))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f, indent=1, default=str)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
