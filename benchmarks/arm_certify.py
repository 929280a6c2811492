"""Try to certify held-out arm problems infeasible (``geometry/arm_certificate.py``) at stated resolutions.

    python benchmarks/arm_certify.py 281/1 297/4 250/6 290/6 [--eps 0.04 0.02] [--max-cells 4000000]

Each argument is a held-out problem as env/pair. For each resolution eps (m), joint j is cut into
ceil(range_j * R_j / eps) cells, R_j the largest reach of a sphere centre from joint j's axis, so a
half cell of any one joint moves no centre more than eps / 2; the fill then says ``certified`` (no
free path joins the ends: the problem is infeasible), ``connected`` (the over-approximation joins
them: nothing is proved) or ``undecided`` (--max-cells ran out). Where connected it reports the route
of cells the fill found: how many of their centres collide and how deep (a finer resolution has to
block those cells, i.e. bring their motion bound L below that depth: ``route_bound`` is L's median
along the route at this resolution). Problems the expert solves make the negative control: they
must never be certified. One JSON line per (problem, eps) on stdout.
"""
import argparse
import json
import time

import numpy as np

from lit_symplan.benchmark.streams import heldout_problem_named
from lit_symplan.geometry.arm_certificate import certify, motion_bounds
from lit_symplan.geometry.arm_collision import configuration_clearance
from lit_symplan.geometry.panda import panda
from lit_symplan.geometry.panda_spheres import panda_spheres
from lit_symplan.geometry.spaces import space_named


def cells_for(eps: float) -> np.ndarray:
    """(7,) cells per joint at resolution eps (m): a half cell of one joint moves no centre beyond eps / 2."""
    m = panda()
    return np.ceil((m.upper - m.lower) * panda_spheres().reach.max(0) / eps).astype(np.int64)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problems", nargs="+", help="held-out problems as env/pair, e.g. 281/1")
    ap.add_argument("--eps", type=float, nargs="+", default=[0.04, 0.02])
    ap.add_argument("--max-cells", type=int, default=4_000_000)
    a = ap.parse_args(argv)
    if not all(e > 0 for e in a.eps):
        raise SystemExit(f"error: --eps must be positive, got {a.eps}")
    arm = space_named("panda")
    for spec in a.problems:
        try:
            p, scene = heldout_problem_named(arm, spec)
        except ValueError as e:
            raise SystemExit(f"error: {e}") from None
        for eps in a.eps:
            t0 = time.perf_counter()
            c = certify(scene, p.start, p.goal, cells_for(eps), max_cells=a.max_cells)
            rec = {"problem": spec, "eps": eps, "cells": c.cells, "status": c.status, "reached": c.reached,
                   "blocked": c.blocked, "seconds": round(time.perf_counter() - t0, 1)}
            if len(c.route):
                clr = configuration_clearance(c.route, scene)
                rec.update(route=len(c.route), route_colliding=int((clr < 0).sum()),
                           route_deepest=round(float(-clr.min()), 4),
                           route_bound=round(float(np.median(motion_bounds(c.route, c.width / 2).max(1))), 4))
            print(json.dumps(rec), flush=True)


if __name__ == "__main__":
    main()
