"""What going through OMPL costs: ``Hybrid.plan`` against ``SimpleSetup.solve`` with
``LearnedPlanner`` (our checks as OMPL's validity checker and motion validator) on the same
held-out queries, one process, interleaved (each query planned both ways before the next, the
order alternating), the same rng per query so both plan the same path.

    OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python benchmarks/ompl_overhead.py
        [--ckpt lit_symplan/checkpoints/fast_cpu.ckpt] [--envs 250-259] [--pairs 4] [--samples N]
        [--steps N] [--ptc seconds|clock]

Timed per query: Hybrid.plan(scene, start, goal, rng); through OMPL: writing the ends into
OMPL states, ``setStartAndGoalStates``, ``clear``, ``solve`` and reading the path back into
numpy; ``--ptc seconds`` solves with ``ss.solve(600.0)`` (OMPL then checks the clock in a thread of its
own), ``--ptc clock`` with ``ss.solve(ob.timedPlannerTerminationCondition(600.0))`` (the clock read
at each check, no thread). Each environment's SimpleSetup and planner are built once, before its
queries (a user reuses them across queries; that set-up is timed apart and printed). Prints the CPU, the load,
both totals and medians, the ratio of the totals and the median of the per-query ratios, and
how many queries gave the same path and the same stage both ways.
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ckpt", default="lit_symplan/checkpoints/fast_cpu.ckpt")
    ap.add_argument("--envs", default="250-259")
    ap.add_argument("--pairs", type=int, default=4)
    ap.add_argument("--samples", type=int, default=None, help="default: the checkpoint's")
    ap.add_argument("--steps", type=int, default=None, help="default: the checkpoint's")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--ptc", choices=("seconds", "clock"), default="seconds")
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

    def via_ompl(q, p):
        ss, _, planner, a, b = setups[p.env_index]
        write(a, p.start)
        write(b, p.goal)
        ss.setStartAndGoalStates(a, b)
        ss.clear()
        planner.rng = np.random.default_rng([args.seed, q])
        ss.solve(600.0) if args.ptc == "seconds" else ss.solve(ob.timedPlannerTerminationCondition(600.0))
        if not ss.haveExactSolutionPath():
            return None, planner.info.get("stage")
        path = ss.getSolutionPath()
        return np.array([read(path.getState(i)) for i in range(path.getStateCount())]), planner.info["stage"]

    p0 = problems[0]                      # compile every stage before anything is timed
    hybrid.warm_up(scenes[p0.env_index], p0.start, p0.goal, np.random.default_rng(0))
    via_ompl(0, p0)
    load0 = os.getloadavg()[0]
    t_h, t_o, same_path, same_stage = [], [], 0, 0
    for q, p in enumerate(problems):
        for which in ((0, 1) if q % 2 == 0 else (1, 0)):
            t = time.perf_counter()
            if which == 0:
                res = via_hybrid(q, p)
                t_h.append(time.perf_counter() - t)
            else:
                path, stage = via_ompl(q, p)
                t_o.append(time.perf_counter() - t)
        same_stage += stage == res.info["stage"]
        same_path += path is not None and res.path is not None and np.array_equal(path, res.path)
    t_h, t_o = np.array(t_h), np.array(t_o)
    print(f"CPU: {device_name('cpu')}; load average {load0:.1f} -> {os.getloadavg()[0]:.1f}")
    polish = 0 if hybrid.polish is None else hybrid.polish.iters
    print(f"checkpoint {args.ckpt}: {hybrid.samples} samples x {hybrid.steps} steps, T {hybrid.temperature}, "
          f"polish {polish}; {len(problems)} queries ({args.envs} x {args.pairs}); --ptc {args.ptc}")
    print(f"Hybrid.plan:            total {t_h.sum():.3f} s, median {np.median(t_h) * 1e3:.1f} ms")
    print(f"SimpleSetup.solve:      total {t_o.sum():.3f} s, median {np.median(t_o) * 1e3:.1f} ms")
    print(f"ratio of totals {t_o.sum() / t_h.sum():.3f}; median per-query ratio {np.median(t_o / t_h):.3f}; "
          f"median difference {np.median(t_o - t_h) * 1e3:+.2f} ms")
    print(f"same path {same_path}/{len(problems)}, same stage {same_stage}/{len(problems)}; per-environment "
          f"set-up (SimpleSetup + LearnedPlanner) median {np.median(setup_seconds) * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
