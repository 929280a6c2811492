"""The rigid-body expert: OMPL RRT-Connect in SE(3), shortcut, resample, refine.

    1. plan: RRT-Connect in SE3StateSpace against rho + margin (``ompl_se3.SE3Context``),
       every edge checked continuously for the swept five-sphere body;
    2. shortcut: OMPL's PathSimplifier on the same validator (vertices only get removed or
       joined by checked geodesics);
    3. resample to 64 waypoints by the SE(3) metric d = |dp| + r_max * angle, keeping every
       vertex (``poses.resample_keep_vertices``): the traced curve is unchanged, so still free;
    4. refine: ``REFINE_ITERS`` rounds of elastic smoothing; each interior waypoint moves by
       ``REFINE_STEP`` toward the geodesic midpoint of its neighbours (position mean, slerp
       midpoint), and a round is accepted only if the dense check at rho + margin still passes
       (otherwise the step is halved). This rounds off RRT corners and evens out the spacing.
    5. final dense check at rho (the evaluator's), so success means the delivered path is free.
Returns the planners' ``PlanResult`` with a (64, 7) pose path.
"""
from __future__ import annotations

import time

import numpy as np
import torch

from ..constants import N_WAYPOINTS, ROBOT_RADIUS, SPACING
from ..geometry.body import L_BODY_OFFSETS
from ..geometry.pose_collision import body_clearance, pose_clearance
from ..geometry.poses import check_poses, resample_keep_vertices
from ..geometry.scene import Scene
from ..geometry.so3 import slerp
from .base import PlanResult
from .common import PLAN_MARGIN, ends_margin, pin_endpoints, rrt_waypoints
from .ompl_rrt import MAX_ITERATIONS, SAFETY_TIMEOUT, check_attempts, check_rrt_options, check_shortcut_rounds
from .ompl_se3 import SE3Context

REFINE_ITERS = 20
REFINE_STEP = 0.5


def elastic_round(x: np.ndarray, step: float) -> np.ndarray:
    """One smoothing round: interior waypoints move by step toward their neighbours' midpoint."""
    t = torch.as_tensor(x)
    a, b, c = t[:-2], t[2:], t[1:-1]
    half = torch.full(a.shape[:1], 0.5, dtype=t.dtype)
    mid_p = 0.5 * (a[:, :3] + b[:, :3])
    mid_q = slerp(a[:, 3:], b[:, 3:], half)
    s = torch.full_like(half, step)
    new_p = c[:, :3] + step * (mid_p - c[:, :3])
    new_q = slerp(c[:, 3:], mid_q, s)
    out = t.clone()
    out[1:-1] = torch.cat([new_p, new_q], -1)
    return out.numpy()


def refine(x: np.ndarray, scene: Scene, rho: float, iters: int = REFINE_ITERS, step: float = REFINE_STEP,
           offsets=L_BODY_OFFSETS) -> tuple[np.ndarray, int]:
    """Accepted-only elastic smoothing of a free path (64, 7) -> (free path, rounds accepted)."""
    accepted = 0
    for _ in range(iters):
        y = elastic_round(x, step)
        if pose_clearance(y, scene, SPACING, rho, offsets) >= 0:
            x, accepted = y, accepted + 1
        else:
            step *= 0.5
            if step < 1e-3:
                break
    return x, accepted


class RigidExpert:
    """RRT-Connect (OMPL SE3StateSpace) + shortcut + SE(3) resampling + refinement.

    max_iterations: RRT-Connect iterations per call (the budget); timeout: a wall-clock safety
    net per call, whose expiry is the failure reason; range: OMPL's RRT range in the SE(3) metric (None:
    OMPL's default, 0.2 x the space's extent); margin added to rho while planning and refining (halved
    for a query whose ends are closer, ``common.ends_margin``: the clearance the data keeps); min_step
    of the swept-body check; shortcut_rounds rounds of OMPL's partial shortcutting (``ompl_rrt.simplify``:
    1 is the paper-replication data's setting; 10 straightens the paths: over 4,000 training paths
    the rotations turn 2.46x the ends' angle after one round, 1.97x after ten, and the centre travels
    1.42x / 1.26x the straight line, but the paths move onto the obstacles, median clearance 0.007
    -> 0.001, and a planner trained on them is worse, RESULTS.md section 5); refine_iters rounds of
    refinement (0 disables it); attempts: RRT-Connect solves from fresh trees before giving up
    (``common.rrt_waypoints``; 1, the setting every rigid dataset was generated with).
    """

    name = "rigid_expert"

    def __init__(self, max_iterations: int = MAX_ITERATIONS, timeout: float = SAFETY_TIMEOUT,
                 range: float | None = None, margin: float = PLAN_MARGIN, min_step: float = 1e-3,
                 refine_iters: int = REFINE_ITERS, rho: float = ROBOT_RADIUS, offsets=L_BODY_OFFSETS,
                 shortcut_rounds: int = 1, attempts: int = 1):
        check_rrt_options(max_iterations, timeout, range, margin, min_step)
        self.shortcut_rounds = check_shortcut_rounds(shortcut_rounds)
        self.attempts = check_attempts(attempts)
        if refine_iters < 0:
            raise ValueError(f"refine_iters must be >= 0, got {refine_iters}")
        self.max_iterations, self.timeout = int(max_iterations), float(timeout)
        self.range, self.margin, self.min_step = range, margin, min_step
        self.refine_iters, self.rho, self.offsets = refine_iters, rho, np.asarray(offsets, np.float64)
        self._ctx = None

    def context(self, scene: Scene, margin: float | None = None) -> SE3Context:
        """The OMPL set-up for (scene, margin), cached for the last scene seen."""
        margin = self.margin if margin is None else margin
        if self._ctx is None or self._ctx[0] is not scene:
            self._ctx = (scene, {})
        cache = self._ctx[1]
        if margin not in cache:
            cache[margin] = SE3Context(scene, self.rho + margin, self.min_step, self.offsets)
        return cache[margin]

    def plan(self, scene: Scene, start, goal, rng: np.random.Generator) -> PlanResult:
        """start, goal (7,) poses -> PlanResult with path (64, 7) (free when success)."""
        t0 = time.perf_counter()
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        start, goal = np.array(start, np.float64), np.array(goal, np.float64)  # pinned exactly as given
        check_poses("start", start)
        check_poses("goal", goal)
        if start.shape != (7,) or goal.shape != (7,):
            raise ValueError(f"start and goal must be single poses (7,), got {start.shape}, {goal.shape}")
        for name, p in (("start", start), ("goal", goal)):
            if body_clearance(p, scene, self.rho, self.offsets) < 0:
                return PlanResult(None, False, f"{name} in collision", time.perf_counter() - t0)
        # an endpoint inside the safety margin (free, but by less than margin): a smaller margin
        margin = ends_margin(self.margin, min(body_clearance(start, scene, self.rho, self.offsets),
                                              body_clearance(goal, scene, self.rho, self.offsets)))
        ctx = self.context(scene, margin)
        info = {"margin": margin}
        x, failed = rrt_waypoints(ctx, start, goal, rng, self,
                                  lambda X: resample_keep_vertices(X, N_WAYPOINTS, ctx.r_max), info, t0)
        if failed:
            return failed
        if self.refine_iters:
            x, info["refine_accepted"] = refine(x, scene, self.rho + margin, self.refine_iters,
                                                offsets=self.offsets)
        x = pin_endpoints(x, start, goal)
        clr = float(pose_clearance(x, scene, SPACING, self.rho, self.offsets))
        info["clearance"] = clr
        ok = clr >= 0
        return PlanResult(x, ok, "" if ok else "resampled path collides", time.perf_counter() - t0, info)
