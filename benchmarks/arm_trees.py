"""How far RRT-Connect's two trees grow on arm problems: a diagnostic for problems the expert leaves
unsolved. An end whose tree stays small after many iterations lies in a pocket of the free space
that almost every extension leaves through a collision (docs/arm.md, "What the three are").

    python benchmarks/arm_trees.py 297/4 266/6 250/6 250/0 [--iterations 20000] [--seed 7]

Each argument is a held-out problem as env/pair. One RRT-Connect solve on the expert's own OMPL
set-up (``ArmExpert().context``: joint limits, the exact sphere-SDF check, the expert's range), then
per tree (1 = grown from the start, 2 = from the goal) its vertex count and how far its vertices
lie from its root (joint-space distance, rad). Needs the arm extra.
"""
import argparse

import numpy as np

from lit_symplan.benchmark.streams import heldout_problem_named
from lit_symplan.geometry.spaces import space_named
from lit_symplan.planners.arm_expert import ARM_RANGE, ArmExpert
from lit_symplan.planners.common import PLAN_MARGIN
from lit_symplan.planners.ompl_rrt import _import_ompl, rrt_connect_problem, termination


def tree_sizes(ctx, start, goal, iterations: int, seed: int, range_: float = ARM_RANGE) -> dict:
    """One RRT-Connect solve of (start, goal) on a CheckedSpace -> {"status", "solved", "trees"}: for
    tree 1 (from the start) and 2 (from the goal) its vertex count and the min / median / max distance
    of its vertices from its root."""
    ob, _, ou = _import_ompl()
    ou.RNG.setSeed(int(seed))
    s, g = ctx.space.allocState(), ctx.space.allocState()
    ctx.write(s, start)
    ctx.write(g, goal)
    pdef, planner = rrt_connect_problem(ctx.si, s, g, range_)
    ptc, _ = termination(ob, int(iterations), 3600.0)
    status = planner.solve(ptc)
    data = ob.PlannerData(ctx.si)
    planner.getPlannerData(data)
    n = data.numVertices()
    tags = np.array([data.getVertex(i).getTag() for i in range(n)])
    X = np.array([ctx.read(data.getVertex(i).getState()) for i in range(n)]).reshape(n, -1)
    trees = {}
    for tag, root in ((1, start), (2, goal)):
        d = np.linalg.norm(X[tags == tag] - root, axis=1)
        stat = (lambda f: float(f(d)) if len(d) else float("nan"))
        trees[tag] = {"vertices": int(len(d)), "min_distance": stat(np.min),
                      "median_distance": stat(np.median), "max_distance": stat(np.max)}
    return {"status": status.asString(), "solved": bool(pdef.hasExactSolution()), "trees": trees}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problems", nargs="+", help="held-out problems as env/pair, e.g. 297/4")
    ap.add_argument("--iterations", type=int, default=20_000)
    ap.add_argument("--seed", type=int, default=7)
    a = ap.parse_args(argv)
    arm = space_named("panda")
    for spec in a.problems:
        try:
            p, scene = heldout_problem_named(arm, spec)
        except ValueError as e:
            raise SystemExit(f"error: {e}") from None
        r = tree_sizes(ArmExpert().context(scene, PLAN_MARGIN), p.start, p.goal, a.iterations, a.seed)
        for tag, name in ((1, "start"), (2, "goal")):
            t = r["trees"][tag]
            print(f"{spec} {r['status']}: {name} tree {t['vertices']} vertices, max distance from its end "
                  f"{t['max_distance']:.2f} rad, median {t['median_distance']:.2f}", flush=True)


if __name__ == "__main__":
    main()
