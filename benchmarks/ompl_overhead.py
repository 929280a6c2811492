"""What going through OMPL costs: ``Hybrid.plan`` against ``SimpleSetup.solve`` with
``LearnedPlanner`` (our checks as OMPL's validity checker and motion validator) on the same
held-out queries, one process, interleaved (each query planned every way before the next, the
order rotating), the same rng per query so every way plans the same path.

    OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python benchmarks/ompl_overhead.py
        [--ckpt lit_symplan/checkpoints/fast_cpu.ckpt] [--envs 250-259] [--pairs 4] [--samples N]
        [--steps N] [--ptc clock seconds short python]

Timed per query: Hybrid.plan(scene, start, goal, rng); through OMPL: writing the ends into
OMPL states, ``setStartAndGoalStates``, ``clear``, ``solve`` and reading the path back into
numpy, with each termination condition of ``--ptc``:
    clock    ``ss.solve(ob.timedPlannerTerminationCondition(600.0))``: the clock read at each
             check, no thread
    seconds  ``ss.solve(600.0)``: OMPL's ``Planner::solve(double)`` evaluates the condition in a
             thread of its own for a limit of 1 s or more (``benchmarks/ompl_ptc.py`` isolates it)
    short    ``ss.solve(0.9)``: under 1 s OMPL builds the condition without the thread
    python   ``ss.solve(ob.PlannerTerminationCondition(lambda: False))``: a Python callable
Each environment's SimpleSetup and planner are built once, before its queries (a user reuses
them across queries; that set-up is timed apart and printed). Prints the CPU, the load, the
totals and medians, per condition the ratio of the totals to Hybrid.plan's and the median of
the per-query ratios, and how many queries gave the same path and the same stage every way.
"""
import argparse
import os
import time

import numpy as np
from ompl import base as ob

from lit_symplan.benchmark.problems import parse_env_range
from lit_symplan.eval.protocol import device_name, problem_set
from lit_symplan.ompl import LearnedPlanner, scene_setup
from lit_symplan.ompl.states import reader, writer
from lit_symplan.planners import Hybrid

CONDITIONS = {"clock": lambda ss: ss.solve(ob.timedPlannerTerminationCondition(600.0)),
              "seconds": lambda ss: ss.solve(600.0),
              "short": lambda ss: ss.solve(0.9),
              "python": lambda ss: ss.solve(ob.PlannerTerminationCondition(lambda: False))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ckpt", default="lit_symplan/checkpoints/fast_cpu.ckpt")
    ap.add_argument("--envs", default="250-259")
    ap.add_argument("--pairs", type=int, default=4)
    ap.add_argument("--samples", type=int, default=None, help="default: the checkpoint's")
    ap.add_argument("--steps", type=int, default=None, help="default: the checkpoint's")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--ptc", nargs="+", choices=tuple(CONDITIONS), default=["clock", "seconds"])
    args = ap.parse_args()
    hybrid = Hybrid.from_checkpoint(args.ckpt, samples=args.samples, steps=args.steps)
    space = hybrid.space
    problems, scenes = problem_set(parse_env_range(args.envs), args.pairs, space=space)
    write, read = writer(space), reader(space)
    setups, setup_seconds = {}, []
    for e, scene in scenes.items():
        t = time.perf_counter()
        ss, checker = scene_setup(space, scene)
        si = ss.getSpaceInformation()
        planner = LearnedPlanner(si, hybrid, scene)
        ss.setPlanner(planner)
        setups[e] = (ss, checker, planner, si.allocState(), si.allocState())
        setup_seconds.append(time.perf_counter() - t)

    def via_hybrid(q, p):
        return hybrid.plan(scenes[p.env_index], p.start, p.goal, np.random.default_rng([args.seed, q]))

    def via_ompl(q, p, condition):
        ss, _, planner, a, b = setups[p.env_index]
        write(a, p.start)
        write(b, p.goal)
        ss.setStartAndGoalStates(a, b)
        ss.clear()
        planner.rng = np.random.default_rng([args.seed, q])
        CONDITIONS[condition](ss)
        if not ss.haveExactSolutionPath():
            return None, planner.info.get("stage")
        path = ss.getSolutionPath()
        return np.array([read(path.getState(i)) for i in range(path.getStateCount())]), planner.info["stage"]

    p0 = problems[0]                      # compile every stage before anything is timed
    hybrid.warm_up(scenes[p0.env_index], p0.start, p0.goal, np.random.default_rng(0))
    for c in args.ptc:
        via_ompl(0, p0, c)
    load0 = os.getloadavg()[0]
    ways = ["hybrid", *args.ptc]
    times = {w: [] for w in ways}
    same_path, same_stage = 0, 0
    for q, p in enumerate(problems):
        k = q % len(ways)
        got = {}
        for w in ways[k:] + ways[:k]:
            t = time.perf_counter()
            if w == "hybrid":
                res = via_hybrid(q, p)
                times[w].append(time.perf_counter() - t)
            else:
                got[w] = via_ompl(q, p, w)
                times[w].append(time.perf_counter() - t)
        same_stage += all(stage == res.info["stage"] for _, stage in got.values())
        same_path += all(path is not None and res.path is not None and np.array_equal(path, res.path)
                         for path, _ in got.values())
    t_h = np.array(times["hybrid"])
    print(f"CPU: {device_name('cpu')}; load average {load0:.1f} -> {os.getloadavg()[0]:.1f}")
    polish = 0 if hybrid.polish is None else hybrid.polish.iters
    print(f"checkpoint {args.ckpt}: {hybrid.samples} samples x {hybrid.steps} steps, T {hybrid.temperature}, "
          f"polish {polish}; {len(problems)} queries ({args.envs} x {args.pairs}), interleaved")
    print(f"Hybrid.plan:       total {t_h.sum():.3f} s, median {np.median(t_h) * 1e3:.1f} ms")
    for c in args.ptc:
        t_o = np.array(times[c])
        print(f"OMPL --ptc {c:8s} total {t_o.sum():.3f} s, median {np.median(t_o) * 1e3:.1f} ms; ratio of "
              f"totals {t_o.sum() / t_h.sum():.3f}; median per-query ratio {np.median(t_o / t_h):.3f}; "
              f"median difference {np.median(t_o - t_h) * 1e3:+.2f} ms")
    print(f"same path {same_path}/{len(problems)}, same stage {same_stage}/{len(problems)} (every way); per-"
          f"environment set-up (SimpleSetup + LearnedPlanner) median {np.median(setup_seconds) * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
