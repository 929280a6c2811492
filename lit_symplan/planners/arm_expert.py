"""The Panda's expert: OMPL RRT-Connect in joint space, shortcut, resample.

    1. plan: RRT-Connect in a RealVectorStateSpace(7) bounded by the URDF's joint limits
       (``JointContext``, a ``CheckedSpace``), valid where the arm's clearance >= margin, every
       edge checked continuously (``arm_collision.segment_free``: conservative advancement with
       the per-sphere speed bound); iteration-based termination (``ompl_rrt.termination``);
    2. shortcut: OMPL's PathSimplifier on the same checks;
    3. resample to 64 waypoints keeping every vertex (``resample_uniform(keep_vertices=True)``
       in R^7): the traced joint-space polyline is unchanged, so still free;
    4. final dense check (``arm_clearance``), so success means the delivered path is free.
"""
from __future__ import annotations

import time

import numpy as np

from ..constants import N_WAYPOINTS, SPACING
from ..geometry.arm_collision import arm_arrays, arm_clearance, config_clearance, configuration_clearance
from ..geometry.arm_collision import segment_free as arm_segment_free
from ..geometry.compiled import scene_arrays
from ..geometry.panda import N_JOINTS, panda
from ..geometry.scene import Scene
from .base import PlanResult
from .common import PLAN_MARGIN, rrt_waypoints
from .ompl_rrt import (
    MAX_ITERATIONS,
    CheckedSpace,
    _import_ompl,
    check_attempts,
    check_escalation,
    check_rrt_options,
    check_shortcut_rounds,
)
from .resample import resample_uniform


def _write(s, x) -> None:
    for i in range(N_JOINTS):
        s[i] = float(x[i])


def _read(s) -> np.ndarray:
    return np.array([s[i] for i in range(N_JOINTS)], dtype=np.float64)



def arm_endpoints(scene: Scene, start, goal):
    """Checked configurations (7,) and their clearances (2,), with the failure ("start in
    collision", "goal in collision") or ''; ValueError for a shape or a joint limit."""
    start, goal = panda().check("start", start), panda().check("goal", goal)
    if start.shape != (N_JOINTS,) or goal.shape != (N_JOINTS,):
        raise ValueError(f"start and goal must be single configurations (7,), got {start.shape}, "
                         f"{goal.shape}")
    ends = configuration_clearance(np.stack([start, goal]), scene)
    why = next((f"{name} in collision" for name, c in zip(("start", "goal"), ends) if c < 0), "")
    return start, goal, ends, why

class JointContext(CheckedSpace):
    """One scene's OMPL joint space for the Panda (clearance >= margin), reused across queries."""

    def __init__(self, scene: Scene, margin: float, min_step: float = 1e-3):
        ob, _, _ = _import_ompl()
        m = panda()
        space = ob.RealVectorStateSpace(N_JOINTS)
        b = ob.RealVectorBounds(N_JOINTS)
        for j in range(N_JOINTS):
            b.setLow(j, float(m.lower[j]))
            b.setHigh(j, float(m.upper[j]))
        space.setBounds(b)
        arrs = scene_arrays(scene)
        full = arm_arrays() + arrs + (int(arrs[1].shape[0]), int(arrs[3].shape[0]))
        T, W = np.empty((m.n_frames, 4, 4)), np.empty((len(arm_arrays()[8]), 3))
        margin, ms = float(margin), float(min_step)

        def valid(s):
            return config_clearance(_read(s), *full, T, W) >= margin

        def motion_free(a, b):
            return arm_segment_free(_read(a), _read(b), margin, ms, *full)

        super().__init__(space, valid, motion_free, _write, _read)


ARM_RANGE = 0.7    # rad: on the slowest held-out problems ~15x faster than OMPL's default (2.4 here)
# The benchmark's escalation after a failed RRT-Connect solve (``benchmarks/arm_benchmark.py``): on the six
# held-out problems that five RRT-Connect seeds left, BKPIECE1 then BIT* solve two (docs/arm.md).
ESCALATION = (("BKPIECE1", 10_000, 0.3), ("BITstar", 30_000, None))


class ArmExpert:
    """RRT-Connect (OMPL, joint space) + shortcut + vertex-keeping resampling for the Panda.

    max_iterations: RRT-Connect iterations per call (the budget); timeout: a wall-clock safety
    net, whose expiry is the failure reason; range: OMPL's RRT range in radians (``ARM_RANGE``;
    None: OMPL's default, 0.2 x the joint box's diagonal); margin: clearance kept while planning (shrunk to
    the ends' own clearance when they are closer); min_step of the continuous edge check;
    shortcut_rounds of OMPL's partial shortcutting (``ompl_rrt.simplify``); attempts: RRT-Connect
    solves from fresh trees before giving up (``common.rrt_waypoints``; 1, the setting of the arm data);
    escalation: (OMPL planner, max_iterations, range) steps tried once each after the attempts fail
    (``ompl_rrt.check_escalation``; ``ESCALATION`` is the benchmark's: what it solves, docs/arm.md).
    """

    name = "arm_expert"

    def __init__(self, max_iterations: int = MAX_ITERATIONS, timeout: float = 60.0,
                 range: float | None = ARM_RANGE, margin: float = PLAN_MARGIN, min_step: float = 1e-3,
                 shortcut_rounds: int = 1, attempts: int = 1, escalation=()):
        check_rrt_options(max_iterations, timeout, range, margin, min_step)
        self.shortcut_rounds = check_shortcut_rounds(shortcut_rounds)
        self.attempts = check_attempts(attempts)
        self.escalation = check_escalation(escalation)
        self.max_iterations, self.timeout = int(max_iterations), float(timeout)
        self.range, self.margin, self.min_step = range, margin, min_step
        self._ctx = None

    def context(self, scene: Scene, margin: float) -> JointContext:
        """The OMPL set-up for (scene, margin), cached for the last scene seen."""
        if self._ctx is None or self._ctx[0] is not scene:
            self._ctx = (scene, {})
        cache = self._ctx[1]
        if margin not in cache:
            cache[margin] = JointContext(scene, margin, self.min_step)
        return cache[margin]

    def plan(self, scene: Scene, start, goal, rng: np.random.Generator) -> PlanResult:
        """start, goal (7,) configurations -> PlanResult with path (64, 7) (free when success)."""
        t0 = time.perf_counter()
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        start, goal, ends, why = arm_endpoints(scene, start, goal)
        if why:
            return PlanResult(None, False, why, time.perf_counter() - t0)
        margin = float(min(self.margin, ends.min()))
        ctx = self.context(scene, margin)
        info = {"margin": margin}
        x, failed = rrt_waypoints(ctx, start, goal, rng, self,
                                  lambda X: resample_uniform(X, N_WAYPOINTS, keep_vertices=True), info, t0)
        if failed:
            return failed
        clr = float(arm_clearance(x, scene, SPACING))
        info["clearance"] = clr
        ok = clr >= 0
        return PlanResult(x, ok, "" if ok else "resampled path collides", time.perf_counter() - t0, info)
