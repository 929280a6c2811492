"""Where ``ss.solve(seconds)`` spends its time with a Python planner: OMPL's termination
conditions around a toy ``ob.Planner`` whose ``solve`` does a fixed amount of work, one process,
interleaved (each round runs every condition once, the order rotating).

    OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python benchmarks/ompl_ptc.py [--rounds 60]
        [--work none torch python evals] [--ms 5]

Conditions (what ``SimpleSetup.solve`` is given):
    seconds   ``ss.solve(600.0)``: OMPL's ``Planner::solve(double)`` builds
              ``timedPlannerTerminationCondition(600, min(600 / 100, 0.1))``, a condition evaluated
              by a thread of its own (started before the planner's solve, joined after it)
    thread    ``ss.solve(ob.timedPlannerTerminationCondition(600.0, 0.1))``: that same condition
              built by hand (the control: it should cost what ``seconds`` costs)
    clock     ``ss.solve(ob.timedPlannerTerminationCondition(600.0))``: the clock read at each
              evaluation, no thread
    python    ``ss.solve(ob.PlannerTerminationCondition(lambda: False))``: a Python callable,
              evaluated at each check (no thread)
Work done in the planner's solve: ``none`` (return at once: the condition's fixed cost), ``torch``
(single-threaded matrix products for about --ms milliseconds, the GIL released inside each),
``python`` (a pure-Python loop of about --ms milliseconds, the GIL held), ``evals`` (the condition
evaluated 1000 times from Python, nothing else: the cost of one evaluation). Prints the CPU, the
load, and per work and condition the median and mean milliseconds of one solve, the difference
of the medians from ``clock``, and per solve (medians) the process's voluntary context switches
(``getrusage(RUSAGE_SELF)``, every thread's, the eval thread's sleeps among them), the main
thread's involuntary ones (``RUSAGE_THREAD``: how often the planning thread was preempted) and
its voluntary ones (the planning thread blocked: joining the eval thread at the end of solve).
"""
import argparse
import os
import resource
import time

import numpy as np
import torch
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from lit_symplan.eval.protocol import device_name

CONDITIONS = ("seconds", "thread", "clock", "python")


def toy_setup(work: str, ms: float):
    """A SimpleSetup on RealVectorStateSpace(3) with a Python planner doing ``work``."""
    a = torch.randn(96, 96, dtype=torch.float64)
    t = time.perf_counter()
    for _ in range(50):
        a @ a
    per_product = (time.perf_counter() - t) / 50
    n_products = max(1, int(ms * 1e-3 / per_product))
    t = time.perf_counter()
    s = 0
    for i in range(100_000):
        s += i
    n_loop = max(1, int(1e5 * ms * 1e-3 / (time.perf_counter() - t)))

    class Toy(ob.Planner):
        def __init__(self, si):
            super().__init__(si, "toy")

        def solve(self, ptc):
            if work == "torch":
                for _ in range(n_products):
                    a @ a
            elif work == "python":
                s = 0
                for i in range(n_loop):
                    s += i
            elif work == "evals":
                for _ in range(1000):
                    ptc()
            pis = self.getPlannerInputStates()
            pis.restart()
            start, goal = pis.nextStart(), pis.nextGoal()
            path = og.PathGeometric(self.getSpaceInformation(), start, goal)
            self.getProblemDefinition().addSolutionPath(path)
            return ob.PlannerStatus(ob.PlannerStatus.EXACT_SOLUTION)

    space = ob.RealVectorStateSpace(3)
    space.setBounds(-1, 1)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(lambda s: True)
    x, y = space.allocState(), space.allocState()
    for i in range(3):
        x[i], y[i] = -0.5, 0.5
    ss.setStartAndGoalStates(x, y)
    ss.setPlanner(Toy(ss.getSpaceInformation()))
    ss.setup()
    return ss


def solve(ss, condition: str) -> tuple[float, int, int, int]:
    """-> (seconds, the process's voluntary switches, the main thread's involuntary and voluntary
    switches)."""
    ss.clear()
    p0, m0 = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_THREAD)
    t = time.perf_counter()
    if condition == "seconds":
        ss.solve(600.0)
    elif condition == "thread":
        ss.solve(ob.timedPlannerTerminationCondition(600.0, 0.1))
    elif condition == "clock":
        ss.solve(ob.timedPlannerTerminationCondition(600.0))
    else:
        ss.solve(ob.PlannerTerminationCondition(lambda: False))
    dt = time.perf_counter() - t
    p1, m1 = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_THREAD)
    return dt, p1.ru_nvcsw - p0.ru_nvcsw, m1.ru_nivcsw - m0.ru_nivcsw, m1.ru_nvcsw - m0.ru_nvcsw


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=60)
    ap.add_argument("--work", nargs="+", default=["none", "torch", "python", "evals"],
                    choices=("none", "torch", "python", "evals"))
    ap.add_argument("--ms", type=float, default=5.0, help="milliseconds of work per solve (torch, python)")
    args = ap.parse_args()
    torch.set_num_threads(1)
    ou.setLogLevel(ou.LOG_NONE)
    load0 = os.getloadavg()[0]
    rows = []
    for work in args.work:
        ss = toy_setup(work, args.ms)
        for c in CONDITIONS:                      # warm: first calls allocate
            solve(ss, c)
        times = {c: [] for c in CONDITIONS}
        for r in range(args.rounds):
            k = r % len(CONDITIONS)
            for c in CONDITIONS[k:] + CONDITIONS[:k]:
                times[c].append(solve(ss, c))
        rows.append((work, {c: np.array(v) for c, v in times.items()}))
    print(f"CPU: {device_name('cpu')}; load average {load0:.1f} -> {os.getloadavg()[0]:.1f}; "
          f"{args.rounds} rounds; --ms {args.ms:g}")
    print(f"{'work':8s} {'condition':9s} {'median ms':>10s} {'mean ms':>9s} {'median - clock':>15s} "
          f"{'voluntary':>10s} {'preempted':>10s} {'blocked':>8s}")
    for work, t in rows:
        ref = np.median(t["clock"][:, 0])
        for c in CONDITIONS:
            x = t[c]
            print(f"{work:8s} {c:9s} {np.median(x[:, 0]) * 1e3:10.3f} {x[:, 0].mean() * 1e3:9.3f} "
                  f"{(np.median(x[:, 0]) - ref) * 1e3:+14.3f} {np.median(x[:, 1]):10.0f} "
                  f"{np.median(x[:, 2]):10.0f} {np.median(x[:, 3]):8.0f}")


if __name__ == "__main__":
    main()
