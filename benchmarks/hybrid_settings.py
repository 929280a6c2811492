"""Choose the fast hybrid's settings on validation environments, never on the protocol's 250-299.

    python benchmarks/hybrid_settings.py polish [--ckpt checkpoints/fast_cpu.ckpt] [--setting 2x2]
    python benchmarks/hybrid_settings.py timed 2x2p3 1x2p5 2x1p5 1x1p5 1x1p10

``polish``: the hybrid (``--setting``: samples x steps, T 0.5, no polish) plans envs 200-249
(10 pairs each); every learned or repaired path is then polished by CHOMP at each (iterations,
margin) of the grid and the mean clearance and length of the returned paths printed beside the
expert's on the same problems. The rule, fixed before the grid ran: the fewest iterations, then
the smallest margin, whose mean clearance reaches the expert's (``planners.hybrid.default_polish``
is its answer, 3 iterations at eps 0.15 for 2 x 2). Untimed: clearance does not depend on load.

``timed``: each setting SxKpP (samples x steps, polish iterations, T 0.5) and the expert plan the
same problems interleaved as ``compare-planners --batch 50`` plans them (the same function), and each
setting's median and mean seconds a query are printed as ratios to the expert's in the same run. The rule:
the lowest median ratio among settings whose mean clearance reaches the expert's. Times are only
worth reading on an otherwise idle machine; name the CPU beside them.
"""
import argparse
import itertools

import numpy as np

from lit_symplan.eval.per_query import records
from lit_symplan.eval.planner_comparison import comparison_rows, evaluate_interleaved
from lit_symplan.eval.protocol import device_name, problem_set
from lit_symplan.planners.chomp import CHOMP
from lit_symplan.planners.common import as_arrays, pin_endpoints
from lit_symplan.planners.expert import Expert
from lit_symplan.planners.hybrid import Hybrid
from lit_symplan.planners.quality import path_length

VALIDATION_ENVS = range(200, 250)
TEMPERATURE = 0.5
ITERS, MARGINS = (2, 3, 5, 10), (0.1, 0.12, 0.15, 0.2)


def parse_setting(spec: str) -> tuple[int, int, int]:
    """'2x2p3' -> (samples 2, steps 2, polish 3); 'SxK' has polish 0."""
    try:
        head, _, polish = spec.partition("p")
        samples, steps = (int(v) for v in head.split("x"))
        out = (samples, steps, int(polish or 0))
    except ValueError:
        raise SystemExit(f"error: setting {spec!r} is not SxK or SxKpP such as 2x2p3") from None
    if out[0] < 1 or out[1] < 1 or out[2] < 0:
        raise SystemExit(f"error: setting {spec!r}: samples and steps must be >= 1, polish >= 0")
    return out


def interleaved(planners: dict, problems, scenes, block: int = 50) -> dict:
    """``eval.planner_comparison.evaluate_interleaved`` (what ``compare-planners`` runs: blocks of
    ``block`` queries, a hybrid sampling its block at once, rng (0, query), the planners' order
    rotating) -> {name: (results mapping, per-query records)}."""
    runs = evaluate_interleaved(planners, problems, scenes, seed=0, progress=False, batch=block)
    return {n: (d, records(d, infos)) for n, (d, infos) in runs.items()}


def polished_quality(d, recs, problems, scenes, polish: CHOMP) -> tuple[float, float]:
    """Mean clearance and length of the hybrid's returned paths (results mapping ``d``, records
    ``recs``) when each learned or repaired path is replaced by its polish where that is free (the
    hybrid's rule; the expert's paths unchanged). Clearances are re-derived from the paths."""
    clr, length = [], []
    for q, (p, r) in enumerate(zip(problems, recs)):
        arr = as_arrays(scenes[p.env_index])
        path = np.asarray(d["samples"][q, 0], np.float64)
        c = arr.clearance(path)
        if r["stage"] in ("learned", "repair"):
            cand = pin_endpoints(polish.optimize(path, arr).path, p.start, p.goal)
            cc = arr.clearance(cand)
            if cc >= 0:
                path, c = cand, cc
        clr.append(c)
        length.append(float(path_length(path)))
    return float(np.mean(clr)), float(np.mean(length))


def choose_polish(rows: list[dict], expert_clearance: float):
    """The rule: fewest iterations, then smallest margin, whose clearance reaches the expert's."""
    ok = [r for r in rows if r["clearance"] >= expert_clearance]
    return min(ok, key=lambda r: (r["iters"], r["eps"])) if ok else None


def polish_grid(ckpt: str, setting: str, envs, pairs: int, iters=ITERS, margins=MARGINS) -> dict:
    samples, steps, _ = parse_setting(setting)
    problems, scenes = problem_set(envs=envs, pairs=pairs)
    hybrid = Hybrid.from_checkpoint(ckpt, samples=samples, steps=steps, temperature=TEMPERATURE, polish=0)
    runs = interleaved({"hybrid": hybrid, "expert": Expert()}, problems, scenes)
    expert, hyb = comparison_rows({n: recs for n, (_, recs) in runs.items()})[::-1]
    d, recs = runs["hybrid"]
    rows = []
    for it, eps in itertools.product(iters, margins):
        polish = CHOMP(iters=it, eta=5.0, lam=0.2, eps=eps, max_step=0.01, check_every=0,
                       stop_when_free=False)
        c, length = polished_quality(d, recs, problems, scenes, polish)
        rows.append({"iters": it, "eps": eps, "clearance": c, "length": length})
    return {"expert_clearance": expert["clearance"], "hybrid_clearance": hyb["clearance"],
            "rows": rows, "choice": choose_polish(rows, expert["clearance"]), "problems": len(problems)}


def timed(ckpt: str, settings: list[str], envs, pairs: int, block: int = 50) -> dict:
    """Each setting and the expert, interleaved block by block on the same problems."""
    problems, scenes = problem_set(envs=envs, pairs=pairs)
    planners = {s: Hybrid.from_checkpoint(ckpt, samples=a, steps=k, temperature=TEMPERATURE, polish=p)
                for s, (a, k, p) in zip(settings, (parse_setting(s) for s in settings))}
    if "expert" in planners:
        raise SystemExit("error: 'expert' is not a setting")
    planners["expert"] = Expert()
    runs = interleaved(planners, problems, scenes, block)
    rows = comparison_rows({n: recs for n, (_, recs) in runs.items()})
    expert = rows.pop()
    out = []
    for r in rows:
        share = r["stages"]["share"]
        out.append({"setting": r["planner"], "solved": r["success"] / 100,
                    "median_ratio": r["median_seconds"] / expert["median_seconds"],
                    "mean_ratio": r["mean_seconds"] / expert["mean_seconds"],
                    "median_ms": 1e3 * r["median_seconds"], "clearance": r["clearance"],
                    "length": r["length"],
                    "stages": {k: round(share.get(k, 0.0) * r["queries"] / 100) for k in
                               ("learned", "repair", "fallback")}})
    ok = [r for r in out if r["clearance"] >= expert["clearance"] and r["solved"] == 1.0]
    return {"expert_median_ms": 1e3 * expert["median_seconds"], "expert_clearance": expert["clearance"],
            "rows": out, "choice": min(ok, key=lambda r: r["median_ratio"]) if ok else None}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mode", choices=("polish", "timed"))
    ap.add_argument("settings", nargs="*", help="timed: settings SxKpP such as 1x1p5")
    ap.add_argument("--ckpt", default="checkpoints/fast_cpu.ckpt")
    ap.add_argument("--setting", dest="polish_setting", default="2x2",
                    help="polish: the samples x steps whose paths are polished (default 2x2)")
    ap.add_argument("--envs", type=int, nargs=2, default=(VALIDATION_ENVS.start, VALIDATION_ENVS.stop),
                    metavar=("FIRST", "STOP"), help="validation environments [FIRST, STOP) (default 200 250)")
    ap.add_argument("--pairs", type=int, default=10)
    a = ap.parse_args(argv)
    envs = range(*a.envs)
    if envs.stop > 250:
        raise SystemExit("error: envs from 250 on are the protocol's held-out set: choose settings elsewhere")
    print(f"{device_name('cpu')}; envs {envs.start}-{envs.stop - 1} x {a.pairs} pairs")
    if a.mode == "polish":
        r = polish_grid(a.ckpt, a.polish_setting, envs, a.pairs)
        print(f"expert clearance {r['expert_clearance']:+.4f}; hybrid {a.polish_setting} unpolished "
              f"{r['hybrid_clearance']:+.4f}")
        print("| iterations | eps | clearance | length |\n|---|---|---|---|")
        for row in r["rows"]:
            print(f"| {row['iters']} | {row['eps']:g} | {row['clearance']:+.4f} | {row['length']:.3f} |")
        c = r["choice"]
        print("choice: " + (f"{c['iters']} iterations at eps {c['eps']:g}" if c
                            else "none reaches the expert"))
        return r
    if not a.settings:
        raise SystemExit("error: timed needs one or more settings such as 1x1p5")
    r = timed(a.ckpt, a.settings, envs, a.pairs)
    print(f"expert median {r['expert_median_ms']:.2f} ms, clearance {r['expert_clearance']:+.4f}")
    print("| setting | solved | median ms | median ratio | mean ratio | clearance | length "
          "| learned / repair / fallback |\n|---|---|---|---|---|---|---|---|")
    for row in r["rows"]:
        s = row["stages"]
        print(f"| {row['setting']} | {100 * row['solved']:.1f} | {row['median_ms']:.2f} "
              f"| {row['median_ratio']:.2f}x "
              f"| {row['mean_ratio']:.2f}x | {row['clearance']:+.4f} | {row['length']:.3f} | "
              f"{s['learned']} / {s['repair']} / {s['fallback']} |")
    c = r["choice"]
    print("choice: " + (c["setting"] if c else "none reaches the expert's clearance"))
    return r


if __name__ == "__main__":
    main()
