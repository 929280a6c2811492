"""Where one query's time goes: the fast hybrid at batch 1 split into its stages, beside the
expert's stages on the same queries, one process, the two planners interleaved query by query
(the order alternating), and beside the network call's own FLOPs at this machine's measured fp32
matmul rate.

    OMP_NUM_THREADS=1 python benchmarks/one_query_stages.py --ckpt checkpoints/fast_cpu.ckpt \\
        --envs 250-299 --pairs 2 --repeats 3 [--torch-network] [--json out.json]
    OMP_NUM_THREADS=1 python benchmarks/one_query_stages.py --config configs/cells/rigid/reduced_local.yaml \\
        configs/cells/rigid/scale_cpu.yaml --samples 1 --steps 1 --envs 250-259 --pairs 1   # (or the arm's)

(the ``lit_symplan`` imported is the installed one, or the checkout first on ``PYTHONPATH``: the
script times whichever code it finds, so one copy of it times two checkouts).

Each stage is timed exclusively (a stage's time excludes the stages called inside it) by
wrapping the functions that do it on the planners' own objects, so the planners run their
normal code. A query's "total" is ``plan``'s own clock (``PlanResult.seconds``'s span); the
stages sum to it up to the timers' overhead (a few microseconds a query, in "bookkeeping").

Hybrid stages: query checks (validation and the scene's forms; the endpoints' dense check is
billed to "dense check"), sampling set-up (``Planner.sample``'s own code: the scene's validation
and conversion, the query's checks, the prior draw; on the one-query route the prior and Euler
kernels too), scene encoding (the obstacle encoder; on the fused path the whole context:
the code and FiLM's query-and-scene part, and on the Reduced frame the query frame and the scene
in it), local geometry (sdf and gradient at the waypoints), FiLM (the blocks' modulation from t,
the query and the code), trunk (the TCN's blocks and head), fused network (``models.fused_tcn``'s
steps: local geometry, FiLM, blocks and head in one kernel, on the Reduced frame the waypoints'
and velocities' frame maps too, where it applies; ``fused_sample``'s prior and Euler updates stay
in sampling set-up), frame (to and from the query frame, the rest of the field), dense check
(``hybrid.SceneForms.clearance`` of the ends, the samples and returned paths), repair (CHOMP), polish (CHOMP),
fallback (the whole expert) and bookkeeping (what is left: numpy/torch conversions, selection,
path quality, the result record). Expert stages: endpoint check, OMPL set-up, RRT-Connect,
shortcut, resample, CHOMP refinement (with its own dense checks), bookkeeping (the final dense check
included).

The roofline row: ``torch.utils.flop_counter.FlopCounterMode``'s count of one field call at
batch 1 (matmuls and convolutions), over the best of ``--matmul-repeats`` 1024^2 fp32 matmuls on
one thread: the time that call would take at the machine's matrix rate.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import torch
from torch.utils.flop_counter import FlopCounterMode

from lit_symplan.benchmark.problems import parse_env_range
from lit_symplan.eval.protocol import device_name, problem_set, warm_up_planner
from lit_symplan.planners.experts import expert_for
from lit_symplan.planners.hybrid import Hybrid


class StageClock:
    """Exclusive time per stage, wall (``perf_counter``) and this thread's CPU (``thread_time``,
    which leaves out the time the thread waited for a core: steadier on a loaded machine): a
    wrapped call bills its own time minus its wrapped callees'. Inside an ``opaque`` stage (the
    hybrid's fallback) the wrapped callees bill nothing of their own."""

    def __init__(self):
        self.totals: dict[str, np.ndarray] = defaultdict(lambda: np.zeros(2))
        self._stack: list[list] = []          # [name, start (wall, cpu), callees' time, opaque]

    @staticmethod
    def now() -> np.ndarray:
        return np.array([time.perf_counter(), time.thread_time()])

    def wrap(self, fn, name: str, opaque: bool = False):
        def timed(*args, **kwargs):
            if self._stack and self._stack[-1][3]:
                return fn(*args, **kwargs)
            self._stack.append([name, self.now(), np.zeros(2), opaque])
            try:
                return fn(*args, **kwargs)
            finally:
                _, t0, inner, _ = self._stack.pop()
                dt = self.now() - t0
                self.totals[name] += dt - inner
                if self._stack:
                    self._stack[-1][2] += dt
        return timed

    def patch(self, owner, attr: str, name: str, opaque: bool = False) -> None:
        setattr(owner, attr, self.wrap(getattr(owner, attr), name, opaque))

    def take(self) -> dict[str, np.ndarray]:
        out, self.totals = dict(self.totals), defaultdict(lambda: np.zeros(2))
        return out


HYBRID_STAGES = ("query checks", "sampling set-up", "scene encoding", "local geometry", "FiLM", "trunk",
                 "fused network", "frame", "dense check", "repair", "polish", "fallback", "bookkeeping")
NETWORK_STAGES = ("scene encoding", "local geometry", "FiLM", "trunk", "fused network", "frame")
EXPERT_STAGES = ("endpoint check", "OMPL set-up", "RRT-Connect", "shortcut", "resample", "CHOMP refinement",
                 "bookkeeping")
#: the rigid body's and the arm's experts: OMPL's solve runs RRT-Connect and its shortcut together
POSE_EXPERT_STAGES = ("endpoint check", "OMPL set-up", "RRT-Connect + shortcut", "resample", "refinement",
                      "final dense check", "bookkeeping")


def instrument_hybrid(h: Hybrid, clock: StageClock) -> None:
    """Wrap the hybrid's stages on its own objects (and the network's module-level helpers, which
    only the hybrid's network calls in this process)."""
    import lit_symplan.models.tcn as tcn
    planner, net = h.sampler, h.sampler.field.network
    clock.patch(h, "plan", "bookkeeping")
    clock.patch(h, "query", "query checks")
    clock.patch(planner, "sample", "sampling set-up")
    clock.patch(planner.field, "forward", "frame")
    clock.patch(net.encoder, "forward", "scene encoding")
    import lit_symplan.models.field as field
    import lit_symplan.models.fused_tcn as fused
    import lit_symplan.planner as planner_module
    import lit_symplan.planners.hybrid as hybrid_module
    for mod, fn, name in ((tcn, "local_geometry_features", "local geometry"),
                          (tcn, "block_modulation", "FiLM"), (tcn, "trunk", "trunk"),
                          (tcn, "fused_context", "scene encoding"),
                          (fused, "frame_context", "scene encoding"),          # the one-query route's
                          (planner_module, "frame_context", "scene encoding"),
                          (tcn, "fused_forward", "fused network"), (field, "fused_field", "fused network"),
                          (fused, "_field_at", "fused network"),
                          (hybrid_module.SceneForms, "clearance", "dense check")):
        if not getattr(getattr(mod, fn), "_timed", False):      # two hybrids share the module's functions
            setattr(mod, fn, clock.wrap(getattr(mod, fn), name))
            getattr(mod, fn)._timed = True
    if h.repair is not None:
        clock.patch(h.repair, "optimize", "repair")
    if h.polish is not None:
        clock.patch(h.polish, "optimize", "polish")
    clock.patch(h.fallback, "plan", "fallback", opaque=True)


def instrument_expert(ex, clock: StageClock) -> tuple:
    """Wrap the expert's stages (the point mass's, the rigid body's or the arm's) -> its stage names."""
    name = type(ex).__name__
    if name in ("RigidExpert", "ArmExpert"):
        from lit_symplan.planners.ompl_rrt import CheckedSpace
        if name == "RigidExpert":
            import lit_symplan.planners.rigid_expert as mod
            names = (("body_clearance", "endpoint check"), ("resample_keep_vertices", "resample"),
                     ("refine", "refinement"), ("pose_clearance", "final dense check"))
        else:
            import lit_symplan.planners.arm_expert as mod
            names = (("arm_endpoints", "endpoint check"), ("resample_uniform", "resample"),
                     ("arm_clearance", "final dense check"))
        clock.patch(ex, "plan", "bookkeeping")
        clock.patch(ex, "context", "OMPL set-up")
        for fn, stage in names:              # the module's names: the hybrid's own checks are not these
            setattr(mod, fn, clock.wrap(getattr(mod, fn), stage))
        CheckedSpace.solve = clock.wrap(CheckedSpace.solve, "RRT-Connect + shortcut")
        return POSE_EXPERT_STAGES
    import lit_symplan.planners.expert as mod
    clock.patch(ex, "plan", "bookkeeping")
    for fn, name in (("endpoint_failure", "endpoint check"), ("shortcut", "shortcut"),
                     ("resample_uniform", "resample")):
        setattr(mod, fn, clock.wrap(getattr(mod, fn), name))
    clock.patch(ex.rrt, "context", "OMPL set-up")
    clock.patch(ex.rrt, "solve_polyline", "RRT-Connect")
    clock.patch(ex.refiner, "refine", "CHOMP refinement")
    return EXPERT_STAGES


def network_flops(h: Hybrid, scene, p) -> int:
    """FLOPs of one field call at batch 1 (1 sample), as torch's counter counts them (on the torch
    forward: the counter does not see the fused kernels, which compute the same products)."""
    field = h.sampler.field
    rows, field.network.fused_rows = field.network.fused_rows, 0
    counter = FlopCounterMode(display=False)
    forward = field.forward

    def counted(*args, **kwargs):
        with counter:
            return forward(*args, **kwargs)

    field.forward = counted
    try:
        h.sampler.sample(scene, p.start, p.goal, num_samples=1, steps=1,
                         generator=torch.Generator().manual_seed(0), temperature=h.temperature)
    finally:
        del field.forward
        field.network.fused_rows = rows
    return int(counter.get_total_flops())


def matmul_rate(n: int = 1024, repeats: int = 10) -> float:
    a, b = torch.randn(n, n), torch.randn(n, n)
    for _ in range(2):
        a @ b
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        a @ b
        best = min(best, time.perf_counter() - t)
    return 2 * n ** 3 / best


def summarise(per_query: list[dict], stages, totals: np.ndarray) -> list[dict]:
    """Per stage: median and mean ms over the queries (0 where a query did not run it), wall and
    CPU, and the share of the mean CPU total; totals (Q, 2) are plan's own spans."""
    rows = []
    for s in (*stages, "total"):
        v = (totals if s == "total" else np.array([q.get(s, np.zeros(2)) for q in per_query])) * 1e3
        rows.append({"stage": s, "wall_median_ms": float(np.median(v[:, 0])),
                     "wall_mean_ms": float(v[:, 0].mean()),
                     "cpu_median_ms": float(np.median(v[:, 1])), "cpu_mean_ms": float(v[:, 1].mean()),
                     "cpu_share": float(v[:, 1].mean() / (totals[:, 1].mean() * 1e3)),
                     "queries_run": int(sum(1 for q in per_query if s == "total" or s in q))})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ckpt", default="checkpoints/fast_cpu.ckpt", help="the hybrid's checkpoint")
    ap.add_argument("--config", nargs="+", default=None,
                    help="instead of --ckpt: an untrained hybrid of these model configs "
                         "(Planner.from_config, e.g. configs/cells/rigid/reduced_local.yaml "
                         "configs/cells/rigid/scale_cpu.yaml): "
                         "the stages' costs of that architecture, not its success rates")
    ap.add_argument("--samples", type=int, default=None, help="the hybrid's samples (default: recorded)")
    ap.add_argument("--steps", type=int, default=None, help="the hybrid's steps (default: recorded)")
    ap.add_argument("--polish", type=int, default=None, help="the hybrid's polish iterations (default: "
                    "recorded)")
    ap.add_argument("--envs", default="250-299", help="held-out environments, e.g. 250-299")
    ap.add_argument("--pairs", type=int, default=2, help="start-goal pairs per environment")
    ap.add_argument("--repeats", type=int, default=3, help="passes over the queries (interleaved)")
    ap.add_argument("--matmul-repeats", type=int, default=10, help="1024^2 matmuls for the rate (best of)")
    ap.add_argument("--compile", default=None, help="Planner compile mode for the hybrid's network")
    ap.add_argument("--torch-network", action="store_true",
                    help="also time a second hybrid whose network runs the torch forward (fused_rows 0), "
                         "interleaved with the others")
    ap.add_argument("--json", type=Path, default=None, help="write the rows here too")
    a = ap.parse_args(argv)
    torch.set_num_threads(1)
    kw = {k: v for k, v in (("samples", a.samples), ("steps", a.steps), ("polish", a.polish))
          if v is not None}

    def hybrid() -> Hybrid:
        if a.config:
            from lit_symplan import Planner
            return Hybrid(Planner.from_config(*a.config), **kw)
        return Hybrid.from_checkpoint(a.ckpt, **kw)

    h = hybrid()
    ex = expert_for(h.space)
    problems, scenes = problem_set(envs=parse_env_range(a.envs), pairs=a.pairs, space=h.space)
    p0 = problems[0]
    flops = network_flops(h, scenes[p0.env_index], p0)          # eager: the counter sees every op
    if a.compile:
        h.sampler.compile_mode = a.compile
    for pl in (h, ex):
        warm_up_planner(pl, scenes[p0.env_index], p0)
    clock = StageClock()                  # one clock: each plan call's stages are taken after it
    planners = {"hybrid": h, "expert": ex}
    stages = {"hybrid": HYBRID_STAGES}
    if a.torch_network:
        ht = hybrid()
        ht.sampler.load_state_dict(h.sampler.state_dict())        # the same weights (an untrained one too)
        ht.sampler.field.network.fused_rows = 0
        warm_up_planner(ht, scenes[p0.env_index], p0)
        planners["hybrid, torch network"] = ht
        stages["hybrid, torch network"] = HYBRID_STAGES
        instrument_hybrid(ht, clock)
    clocks = {n: clock for n in planners}
    instrument_hybrid(h, clock)
    stages["expert"] = instrument_expert(ex, clock)
    per_query = {n: [] for n in planners}
    totals = {n: [] for n in planners}
    stage_of, failed = defaultdict(int), defaultdict(int)
    load0 = os.getloadavg()
    rate = matmul_rate(repeats=a.matmul_repeats)
    for r in range(a.repeats):
        for q, p in enumerate(problems):
            names = list(planners)
            k = (q + r) % len(names)
            order = names[k:] + names[:k]                 # each planner first as often as the others
            for n in order:
                rng = np.random.default_rng([0, q])
                clocks[n].take()
                t = StageClock.now()
                res = planners[n].plan(scenes[p.env_index], p.start, p.goal, rng)
                totals[n].append(StageClock.now() - t)
                per_query[n].append(clocks[n].take())
                if n == "hybrid" and r == 0:
                    stage_of[res.info.get("stage", "none")] += 1
                if not res.success:             # kept in the times (the arm's expert fails some)
                    failed[n] += 1
    rate = max(rate, matmul_rate(repeats=a.matmul_repeats))
    load1 = os.getloadavg()
    totals = {n: np.array(v) for n, v in totals.items()}
    rows = {n: summarise(per_query[n], stages[n], totals[n]) for n in planners}
    med = {n: np.median(totals[n], 0).tolist() for n in planners}       # [wall, cpu] seconds
    mean = {n: totals[n].mean(0).tolist() for n in planners}
    roofline_ms = flops / rate * 1e3
    print(f"{device_name('cpu')}; load average {load0[0]:.1f} at the start, {load1[0]:.1f} at the end; "
          f"{len(problems)} queries x {a.repeats} passes, hybrid and expert interleaved; "
          f"hybrid {'untrained ' + ' + '.join(a.config) if a.config else a.ckpt} on {h.space.name} "
          f"({h.samples} x {h.steps}, T {h.temperature}, polish "
          f"{0 if h.polish is None else h.polish.iters}{', compile ' + a.compile if a.compile else ''}); "
          f"stages solved (first pass): {dict(stage_of)}; failed queries (every pass): {dict(failed)}\n")
    print("| planner | stage | wall median ms | wall mean ms | CPU median ms | CPU mean ms | share of CPU "
          "| queries |")
    print("|---|---|---|---|---|---|---|---|")
    for n in planners:
        for r in rows[n]:
            print(f"| {n} | {r['stage']} | {r['wall_median_ms']:.3f} | {r['wall_mean_ms']:.3f} | "
                  f"{r['cpu_median_ms']:.3f} | {r['cpu_mean_ms']:.3f} | {r['cpu_share']:.0%} | "
                  f"{r['queries_run']} |")
    net = [r for r in rows["hybrid"] if r["stage"] in NETWORK_STAGES]
    net_cpu = sum(r["cpu_mean_ms"] for r in net)
    for n in planners:
        if n == "expert":
            continue
        for i, what in enumerate(("wall", "CPU")):
            print(f"\n{what}: median ratio {n} / expert {med[n][i] / med['expert'][i]:.2f}x, "
                  f"mean ratio {mean[n][i] / mean['expert'][i]:.2f}x")
    print(f"\nnetwork call (1 sample, 1 step): {flops / 1e6:.2f} MFLOP; fp32 matmul rate {rate / 1e9:.1f} "
          f"GFLOP/s (1024^2, one thread, best of {2 * a.matmul_repeats}) -> {roofline_ms:.3f} ms at that "
          f"rate; the network stages' mean CPU time {net_cpu:.3f} ms = {net_cpu / roofline_ms:.1f}x it")
    if a.json:
        a.json.write_text(json.dumps({"rows": rows, "median_wall_cpu_s": med, "mean_wall_cpu_s": mean,
                                      "flops": flops,
                                      "matmul_rate": rate, "load": [load0[0], load1[0]],
                                      "stages_solved": dict(stage_of), "failed": dict(failed)}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
