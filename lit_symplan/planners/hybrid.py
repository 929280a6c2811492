"""The hybrid planner: a learned sampler behind a collision check, with classical repair and
fallback, so that it solves every query and the question becomes how fast and how well.

    1. learned   draw ``samples`` trajectories in one batched call (optionally cost-guided),
                 check each densely, return the best free one ("shortest" or "clearance"),
                 polished when ``polish`` is set (below);
    2. repair    if none is free, warm-start CHOMP from the ``repair_from`` samples that collide
                 least (highest dense clearance, i.e. the shallowest penetration), one after the
                 other, and return the first that passes the dense check;
    3. fallback  else the expert pipeline (``Expert``: RRT-Connect + shortcut + resample + CHOMP
                 refinement), reused as it is, on a copy of the query's rng taken before the
                 learned stage's draw: it runs exactly the plan the expert alone makes with that
                 rng, so the hybrid solves every query the expert solves (up to the expert's
                 wall-clock safety net).

``polish`` (a CHOMP, or N for ``default_polish(N)``; off by default): the path a learned or a
repair stage returns is run through it, as the expert's own paths are through its refiner, and
the polished path replaces it only when it passes the dense check (``info["polished"]``); the
fallback's path is the expert's, refined already. Three to five iterations at a wider margin buy
the expert's clearance for a fraction of a millisecond (RESULTS.md section 9.6).

Every classical stage stops on iteration counts (CHOMP's ``iters``, RRT-Connect's
``max_iterations``), never on the clock, so the path is a function of (scene, query, rng state)
on an idle or a loaded machine; wall time is only recorded. ``PlanResult.info`` holds per query:
``stage`` (which stage solved it, or "none"), ``stage_seconds`` (each stage run), ``learned_free``
(free samples out of ``samples``), ``repairs`` (CHOMP runs), ``stalled`` (repairs given up early:
the point mass's ``repair_stall``, a space CHOMP's ``patience``), and the returned path's
``length``, ``clearance`` and ``roughness`` (``planners.quality``); ``PlanResult.seconds`` is
the time to the solution, all stages included.

The sampler is anything with ``sample(scene, start, goal, num_samples, steps, generator,
guidance=...)`` returning (num_samples, 64, D), e.g. ``lit_symplan.Planner``; its ``space``
(``geometry.spaces``, the point mass when it has none) gives D, the dense check
(``StateSpace.clearance``) and the fallback (``planners.experts.expert_for(space)``). Repair and
polish are CHOMP in the space's own coordinates: the point mass's compiled ``CHOMP``, else
``SpaceCHOMP`` (``planners.chomp_space``: joint angles for the arm, the tangent (v, omega) for
poses) with the space's settings (``chomp_for``, ``polish_for``). Lengths and roughness are of
the space's path coordinates (a pose's reference point, an arm's joint angles).

    hybrid = Hybrid.from_checkpoint("checkpoints/best_cpu.ckpt")
    res = hybrid.plan(scene, start, goal, np.random.default_rng(0))
    res.info["stage"], res.seconds, res.path

The stages are public, so that another driver (the OMPL planner, ``lit_symplan.ompl``) runs
this implementation with a judge of its own: ``query`` (a checked ``Query``), ``learned`` (the
candidates), ``check`` (our dense check), ``preference`` and ``repair_order`` (which candidate
first), ``repaired``, ``polished``, ``fall_back``; and ``choose(query, paths, accepts, stop)``,
the learned, repair and polish stages with ``accepts`` judging every candidate (None: our dense
check, which is ``plan``) and ``stop`` asked between candidates (an OMPL termination condition).
"""
from __future__ import annotations

import inspect
import time
from dataclasses import dataclass

import numpy as np
import torch

from ..constants import N_WAYPOINTS, ROBOT_RADIUS
from ..geometry.compiled import batched_scene_arrays, clearance_rows
from ..geometry.scene import Scene
from ..geometry.spaces import Euclidean3
from ..scene_memo import LastScene
from .base import PlanResult
from .chomp import CHOMP
from .chomp_space import SpaceCHOMP, chomp_for, polish_for
from .common import as_arrays, check_rng, pin_endpoints, straight_line
from .experts import expert_for
from .quality import path_length, path_roughness

STAGES = ("learned", "repair", "fallback")


class SceneForms:
    """A scene as the hybrid's stages read it, made once per scene: ``stacked`` (a batch of one,
    for the space's dense check), ``arrays`` (what CHOMP and the fallback read: the point mass's
    ``SceneArrays``, else the scene) and, for the point mass, ``rows`` (``batched_scene_arrays`` of
    the stacked scene, which its dense check reads)."""

    def __init__(self, scene: Scene, points: bool):
        self.stacked = Scene.stack([scene.to_numpy()])
        self.arrays = as_arrays(scene) if points else scene
        self.rows = batched_scene_arrays(self.stacked) if points else None

    def clearance(self, space, paths: np.ndarray, rho: float) -> np.ndarray:
        """The space's dense check of paths (B, N, D) in this scene -> (B,)."""
        env = np.zeros(len(paths), np.int64)
        if self.rows is not None:                   # Euclidean3.clearance, its arrays made once
            return clearance_rows(paths, env, self.rows, rho=rho)
        return space.clearance(paths, env, self.stacked, rho=rho)


@dataclass(frozen=True)
class Query:
    """A checked query: ``start``, ``goal`` (D,) float64 in ``scene``; ``arrays``: what the CHOMP
    stages and the fallback read (the point mass's ``SceneArrays``, else the scene); ``why``: ''
    or why our dense check refuses it ("start in collision", "goal in collision"); ``forms``: the
    scene's ``SceneForms`` (None: looked up again)."""
    scene: Scene
    start: np.ndarray
    goal: np.ndarray
    arrays: object
    why: str = ""
    forms: SceneForms | None = None


@dataclass(frozen=True)
class Choice:
    """What ``Hybrid.choose`` returns: the path (64, D), its stage ("learned" or "repair") and its
    clearance by our dense check."""
    path: np.ndarray
    stage: str
    clearance: float


def _never() -> bool:
    return False


class _RngBefore:
    """A query's rng as it was before the learned stage's draw, for the fallback: its bit
    generator's state, rebuilt into a Generator only when the query falls back (a deep copy at
    every query cost about 100 us, more than most of a batch-1 query's glue). The same draws as
    ``copy.deepcopy(rng)`` (the whole state is the bit generator's ``state``)."""

    def __init__(self, rng: np.random.Generator):
        self.kind, self.state = type(rng.bit_generator), rng.bit_generator.state

    def generator(self) -> np.random.Generator:
        bits = self.kind(0)
        bits.state = self.state
        return np.random.Generator(bits)


def _samples(x, want: tuple) -> np.ndarray:
    """A sampler's output as float64 numpy of shape ``want`` (..., samples, 64, D); ValueError for
    another shape or a sample with NaN or inf (the point mass's dense check skips NaN segments,
    so it would call such a path free)."""
    x = np.asarray(torch.as_tensor(x).detach().cpu().double().numpy())
    if x.shape != want:
        raise ValueError(f"sampler returned shape {x.shape}, expected {want}")
    bad = ~np.isfinite(x).all(axis=(-2, -1))
    if bad.any():
        raise ValueError(f"sampler returned NaN or inf in {int(bad.sum())} of {bad.size} samples")
    return x
DEFAULT_SAMPLES, DEFAULT_STEPS = 20, 8    # a sampler that records neither (the paper's 20 x 8)
SELECTIONS = ("shortest", "clearance")
#: the point mass's repair gives up after this many iterations without its deepest penetration rising
#: by more than REPAIR_STALL_TOL (``CHOMP(stall_iters=...)``). On envs 200-249 (outside the protocol's)
#: it stopped 31 of 37 failing repairs (at 145 of their 300 iterations, median) and 1 of 293 repairs
#: that would have succeeded (one stuck at one depth for 250 iterations); the bolder 60 / 1e-3, best
#: there, turned 2 of 248 held-out repairs into fallbacks (BENCHMARKS.md "One query at a time")
REPAIR_STALL, REPAIR_STALL_TOL = 75, 1e-4


def default_polish(iters: int = 3) -> CHOMP:
    """The hybrid's polish: the expert's CHOMP refiner (``expert.default_refiner``: eta 5, lam 0.2,
    max_step 0.01) for ``iters`` iterations at a wider obstacle margin, eps 0.15 (the refiner's
    0.1 needs about three times the iterations for the same clearance), and no dense checks inside
    (the hybrid checks the result once). The margin was chosen on envs 200-249, outside the
    protocol's (``benchmarks/hybrid_settings.py polish``); the shipped fast hybrid's 5 iterations by
    its ``timed`` rule."""
    return CHOMP(iters=iters, eta=5.0, lam=0.2, eps=0.15, max_step=0.01, check_every=0, stop_when_free=False,
                 objective_ends=False)


def _count(name: str, v, minimum: int) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {v!r}")
    return int(v)


class Hybrid:
    """Hyper-parameters (defaults): samples, steps, temperature and polish from the sampler when it
    records them (a checkpoint's ``planning_defaults``: its ``hybrid_samples``, ``hybrid_steps``,
    ``hybrid_temperature``, ``hybrid_polish``), steps else from its objective's ``steps`` (a distilled
    few-step sampler plans with its own), else 20 samples x 8 steps, T 1, no polish; select
    "shortest", repair_from 3,
    repair = the space's CHOMP (the point mass's ``CHOMP()``, the planner setting: 300 iterations,
    stop at the first free iterate; else ``chomp_space.chomp_for(space)``), repair_stall None (the
    point mass's CHOMP repair gives up once its deepest penetration has risen by at most
    ``REPAIR_STALL_TOL`` = 1e-4 over ``REPAIR_STALL`` = 75 iterations: a repair that stalls there rarely
    succeeds later, and a failing one would run all 300 iterations before the fallback; N: over N
    iterations, 0: never, the run as the repair CHOMP is set; another space's repair has no such
    stop, only 0 or None), fallback = the
    space's expert (``Expert()``, ``RigidExpert()``, ``ArmExpert()``), guidance
    None (``objectives.guidance``; the first stage's sampling uses it when given), precision None
    (the sampler's own), temperature 1 (the prior's std times this in the learned stage; below 1
    more samples are free and fewer are diverse: RESULTS.md section 9.4), polish None (a CHOMP
    run on the learned and repaired paths, or an iteration count N for the space's polish:
    ``default_polish(N)`` for points, ``chomp_space.polish_for(space, N)`` else; 0 is none)."""

    name = "hybrid"

    def __init__(self, sampler, samples: int | None = None, steps: int | None = None,
                 select: str = "shortest", repair_from: int = 3, repair: CHOMP | None = None, fallback=None,
                 guidance=None, precision: str | None = None, rho: float = ROBOT_RADIUS,
                 temperature: float | None = None, polish: CHOMP | SpaceCHOMP | int | None = None,
                 repair_stall: int | None = None):
        if not callable(getattr(sampler, "sample", None)):
            raise ValueError(f"sampler must have a sample(scene, start, goal, ...) method, got "
                             f"{type(sampler).__name__}")
        if select not in SELECTIONS:
            raise ValueError(f"select must be one of {SELECTIONS}, got {select!r}")
        if repair is not None and not isinstance(repair, (CHOMP, SpaceCHOMP)):
            raise ValueError(f"repair must be a CHOMP, a SpaceCHOMP or None, got {type(repair).__name__}")
        if fallback is not None and not callable(getattr(fallback, "plan", None)):
            raise ValueError(f"fallback must have a plan(scene, start, goal, rng) method, got "
                             f"{type(fallback).__name__}")
        self.sampler = sampler
        # a sampler that checks the endpoints itself (Planner) is told not to: query() does
        self._ends_checked_twice = "check_endpoints" in inspect.signature(sampler.sample).parameters
        self._forms = LastScene()                  # a scene's SceneForms, once per scene
        self.space = getattr(sampler, "space", None) or Euclidean3()
        self.points = self.space == Euclidean3()
        if guidance is not None:
            from ..objectives.guidance import check_guidance
            check_guidance(guidance, self.space)
        self._check_chomp("repair", repair)
        recorded = getattr(sampler, "planning_defaults", None) or {}
        if samples is None:
            samples = recorded.get("samples") or DEFAULT_SAMPLES
        if steps is None:
            steps = (recorded.get("steps") or getattr(getattr(sampler, "objective", None), "steps", None)
                     or DEFAULT_STEPS)
        self.samples = _count("samples", samples, 1)
        self.steps = _count("steps", steps, 1)
        self.repair_from = _count("repair_from", repair_from, 0)
        self.select, self.guidance, self.precision, self.rho = select, guidance, precision, float(rho)
        from ..objectives.prior import check_temperature
        self.temperature = check_temperature(recorded.get("temperature", 1.0) if temperature is None
                                             else temperature)
        self.polish = self._polisher(recorded.get("polish") if polish is None else polish)
        if repair is None:
            repair = (CHOMP(rho=self.rho, objective_ends=False) if self.points else   # no objective read
                      chomp_for(self.space, rho=self.rho))
        self.repair = repair
        points_chomp = isinstance(repair, CHOMP)
        self.repair_stall = (REPAIR_STALL if points_chomp else 0) if repair_stall is None else \
            _count("repair_stall", repair_stall, 0)
        if self.repair_stall and not points_chomp:
            raise ValueError(f"repair_stall {self.repair_stall}: only the point mass's CHOMP repair stops "
                             f"early, not a {type(repair).__name__} (0 or None)")
        if fallback is None:         # the arm's spheres carry their own radii: no rho for its expert
            fallback = expert_for(self.space, **({"rho": self.rho} if self.space.uses_rho else {}))
        self.fallback = fallback

    def _check_chomp(self, what: str, chomp) -> None:
        """ValueError unless ``chomp`` (a repair or polish) optimises paths of the sampler's space."""
        if chomp is None:
            return
        own = chomp.space if isinstance(chomp, SpaceCHOMP) else Euclidean3()
        if own != self.space:
            raise ValueError(f"{what}: a CHOMP in {own!r} cannot optimise the sampler's paths in "
                             f"{self.space!r} (SpaceCHOMP(space) optimises any space's)")

    def _polisher(self, polish) -> CHOMP | SpaceCHOMP | None:
        if polish is not None and not isinstance(polish, (CHOMP, SpaceCHOMP)):
            n = _count("polish", polish, 0)
            if not n:
                return None
            polish = default_polish(n) if self.points else polish_for(self.space, n, rho=self.rho)
        self._check_chomp("polish", polish)
        return polish

    @classmethod
    def from_checkpoint(cls, path, map_location="cpu", precision: str = "auto", **kwargs) -> "Hybrid":
        """A hybrid around ``Planner.from_checkpoint(path)``; kwargs go to ``Hybrid`` (samples,
        temperature, polish and steps left out come from the checkpoint: its planning defaults,
        its objective's steps)."""
        from ..planner import Planner
        return cls(Planner.from_checkpoint(path, map_location=map_location, precision=precision), **kwargs)

    def describe(self) -> dict:
        """Plain-data settings (metrics.json's config.hybrid)."""
        g = self.guidance
        out = {"samples": self.samples, "steps": self.steps, "temperature": self.temperature,
               "select": self.select,
               "repair_from": self.repair_from,
               "repair_iters": self.repair.iters,
               "repair_stall": self.repair_stall,
               "polish_iters": 0 if self.polish is None else self.polish.iters,
               "fallback": getattr(self.fallback, "name", type(self.fallback).__name__),
               "guidance": None if g is None else (g.describe() if hasattr(g, "describe") else repr(g)),
               "state_space": self.space.name}
        return out

    # ------------------------------------------------------------------ stages (the OMPL planner's too)
    def _sampling_options(self) -> dict:
        """The keyword arguments of the learned stage's sampler call beyond the counts (a default
        passes nothing, so a sampler without the option still works)."""
        kw = {} if self.guidance is None else {"guidance": self.guidance}
        if self.precision is not None:
            kw["precision"] = self.precision
        if self.temperature != 1.0:
            kw["temperature"] = self.temperature
        return kw

    def query(self, scene: Scene, start, goal) -> Query:
        """Check a query (shapes, the space's own check of each end, the scene) -> ``Query``, whose
        ``why`` says when our dense check finds an endpoint in collision."""
        D = self.space.dim
        ends = []
        for name, v in (("start", start), ("goal", goal)):
            a = np.array(v, dtype=np.float64)
            if a.shape != (D,):
                raise ValueError(f"{name} must have shape ({D},), got {a.shape}")
            self.space.check(name, a)
            ends.append(a)
        forms = self._scene_forms(scene)
        c = forms.clearance(self.space, np.stack(ends)[:, None], self.rho)       # one-waypoint paths
        why = "start in collision" if c[0] < 0 else "goal in collision" if c[1] < 0 else ""
        return Query(scene, ends[0], ends[1], forms.arrays, why, forms)

    def _scene_forms(self, scene: Scene) -> SceneForms:
        if not isinstance(scene, Scene):
            raise ValueError(f"expected a Scene, got {type(scene).__name__}")
        return self._forms.get(scene, None, lambda: SceneForms(scene, self.points))

    def learned(self, query: Query, rng: np.random.Generator) -> np.ndarray:
        """The learned candidates: ``samples`` paths (samples, 64, D) float64 from one sampler
        call, seeded by one draw from ``rng``, the ends pinned to the query's; a sample with NaN
        or inf is a ValueError."""
        gen = torch.Generator().manual_seed(int(rng.integers(0, 2**63 - 1)))
        kw = self._sampling_options()
        if self._ends_checked_twice:
            kw["check_endpoints"] = False        # query() has checked them, densely
        x = self.sampler.sample(query.scene, query.start, query.goal, num_samples=self.samples,
                                steps=self.steps, generator=gen, **kw)
        x = _samples(x, (self.samples, N_WAYPOINTS, self.space.dim))
        x[:, 0], x[:, -1] = query.start, query.goal
        return x

    def check(self, paths: np.ndarray, scene: Scene) -> np.ndarray:
        """The space's dense check of paths (B, N, D) in one scene -> their clearance (B,), >= 0
        where free."""
        return self._scene_forms(scene).clearance(self.space, paths, self.rho)

    def _check(self, paths: np.ndarray, query: Query) -> np.ndarray:
        """``check`` in the query's scene (its forms made already)."""
        forms = query.forms if query.forms is not None else self._scene_forms(query.scene)
        return forms.clearance(self.space, paths, self.rho)

    def preference(self, paths: np.ndarray, clearance: np.ndarray) -> np.ndarray:
        """The learned candidates' indices, the preferred first: by path length ("shortest") or by
        clearance, largest first ("clearance"); ties in sample order. The first free one is the
        shortest (the clearest) free sample."""
        if len(paths) == 1:
            return np.zeros(1, np.int64)
        key = (path_length(self.space.path_coordinates(paths)) if self.select == "shortest" else -clearance)
        return np.argsort(key, kind="stable")

    def repair_order(self, clearance: np.ndarray) -> np.ndarray:
        """The ``repair_from`` samples that collide least (largest clearance first), ties in sample order."""
        return np.argsort(-clearance, kind="stable")[:self.repair_from]

    def repaired(self, query: Query, path: np.ndarray, info: dict | None = None) -> np.ndarray | None:
        """CHOMP (``repair``, given up early by ``repair_stall``, or by a space CHOMP's ``patience``) from
        one path -> the result, ends pinned, when CHOMP calls it free, else None; ``info["stalled"]``
        counts the repairs given up (a run that ended before its iterations, not free)."""
        if self.repair_stall:
            r = self.repair.optimize(path, query.arrays, stall_iters=self.repair_stall,
                                     stall_tol=REPAIR_STALL_TOL)
        else:
            r = self.repair.optimize(path, query.arrays)
        if not r.free and r.iters < self.repair.iters and info is not None:
            info["stalled"] = info.get("stalled", 0) + 1
        return pin_endpoints(r.path, query.start, query.goal) if r.free else None

    def polished(self, query: Query, path: np.ndarray) -> np.ndarray:
        """``polish`` run on a path -> the result, ends pinned (not yet judged)."""
        return pin_endpoints(self.polish.optimize(path, query.arrays).path, query.start, query.goal)

    def fall_back(self, query: Query, rng: np.random.Generator) -> PlanResult:
        """The fallback planner (the space's expert) on the query."""
        return self.fallback.plan(query.arrays, query.start, query.goal, rng)

    def choose(self, query: Query, paths: np.ndarray, accepts=None, stop=None, info: dict | None = None,
               t_learned: float | None = None) -> Choice | None:
        """The learned, repair and polish stages on the learned candidates ``paths`` (samples, 64, D),
        judged by ``accepts`` -> the first path accepted, or None (then the caller falls back).

        accepts: path (64, D) -> bool, the judge of every candidate (the learned ones in the order
        of ``preference``, the repaired ones, the polished one); None: our dense check (clearance
        >= 0). Whatever the judge, the repairs start from the samples our dense check finds least
        in collision. stop: () -> bool, asked before each candidate and each stage (an OMPL
        termination condition); None: never. info: the record to fill (``stage_seconds``,
        ``learned_free``, ``repairs``, ``stalled``, ``polished``; ``checked``, the candidates the judge
        saw, with a judge); t_learned: when the learned stage began (its sampling), default now."""
        t = time.perf_counter() if t_learned is None else t_learned
        info = {} if info is None else info
        secs = info.setdefault("stage_seconds", {})
        stop = stop or _never

        def judge(path, clr) -> bool:
            if accepts is None:
                return clr >= 0
            info["checked"] = info.get("checked", 0) + 1
            return bool(accepts(path))

        def chosen(path, stage, t_stage, clr) -> Choice:
            secs[stage] = time.perf_counter() - t_stage
            if self.polish is not None and not stop():
                t_polish = time.perf_counter()
                polished = self.polished(query, path)
                c = float(self._check(polished[None], query)[0])
                info["polished"] = judge(polished, c)
                if info["polished"]:
                    path, clr = polished, c
                secs["polish"] = time.perf_counter() - t_polish
            return Choice(path, stage, clr)

        clearance = self._check(paths, query)
        info["learned_free"] = int((clearance >= 0).sum())
        for i in self.preference(paths, clearance):
            if stop():
                break
            if judge(paths[i], clearance[i]):
                return chosen(pin_endpoints(paths[i], query.start, query.goal), "learned", t,
                              float(clearance[i]))
        secs["learned"] = time.perf_counter() - t
        if not self.repair_from or stop():
            return None
        t = time.perf_counter()
        info["repairs"], info["stalled"] = 0, 0
        for i in self.repair_order(clearance):
            if stop():
                break
            info["repairs"] += 1
            path = self.repaired(query, paths[i], info)
            if path is not None:
                c = float(self._check(path[None], query)[0])
                if judge(path, c):
                    return chosen(path, "repair", t, c)
        secs["repair"] = time.perf_counter() - t
        return None

    def warm_up(self, scene: Scene, start, goal, rng: np.random.Generator) -> None:
        """Run every stage once on this query (sampling, a CHOMP repair from the straight line,
        the fallback), so compilation is never billed to a timed query."""
        q = self.query(scene, start, goal)
        if q.why:
            return
        self.learned(q, rng)
        self.repair.optimize(self._line(q.start, q.goal), q.arrays)
        if self.polish is not None:
            self.polish.optimize(self._line(q.start, q.goal), q.arrays)
        self.fall_back(q, rng)

    def _line(self, start, goal) -> np.ndarray:
        """The space's geodesic (64, D) from start to goal (the point mass's straight line)."""
        if self.points:
            return straight_line(start, goal, N_WAYPOINTS)
        s, g = (torch.as_tensor(v)[None] for v in (start, goal))
        return self.space.geodesic(s, g, N_WAYPOINTS)[0].numpy()

    def plan(self, scene: Scene, start, goal, rng: np.random.Generator) -> PlanResult:
        """start, goal (D,) -> PlanResult with a (64, D) path and the stage record in ``info``."""
        t0 = time.perf_counter()
        q = self.query(scene, start, goal)
        check_rng(rng)
        if q.why:
            return PlanResult(None, False, q.why, time.perf_counter() - t0, {"stage": "none"})
        t = time.perf_counter()
        fallback_rng = _RngBefore(rng)         # the expert's rng, as if it planned alone
        return self._after_sampling(q, self.learned(q, rng), fallback_rng, t0, t)

    def plan_batch(self, scenes, starts, goals, rngs) -> list[PlanResult]:
        """Many queries, the learned stage of all of them in one batched network call.

        scenes: one Scene per query; starts, goals (B, D); rngs: one Generator per query. The
        sampler's ``sample_batch`` draws every query's ``samples`` together (the network's
        per-call cost is paid once for the batch, not once a query); each query is then checked,
        repaired and falls back on its own, exactly as in ``plan``. A query's ``seconds`` is its
        share of the batched call (the call's time over the queries in it) plus its own stages;
        ``info["batch"]`` is the number of queries sampled together. Each query's rng gives one
        draw, as in ``plan``, and the batched call's noise is seeded by the first query's, so a
        learned path depends on the batch it was planned in, while the fallback sees each rng as
        in ``plan`` (copied before that draw); ``plan`` (one query at a time) is unchanged. A sampler without
        ``sample_batch`` plans the queries one by one.
        """
        starts, goals = np.asarray(starts, np.float64), np.asarray(goals, np.float64)
        if not (len(scenes) == len(starts) == len(goals) == len(rngs)):
            raise ValueError(f"plan_batch needs one scene, start, goal and rng per query, got {len(scenes)}, "
                             f"{len(starts)}, {len(goals)}, {len(rngs)}")
        if not callable(getattr(self.sampler, "sample_batch", None)):
            return [self.plan(*q) for q in zip(scenes, starts, goals, rngs)]
        t0 = time.perf_counter()
        queries, out = [], [None] * len(scenes)
        for i, (scene, s, g, rng) in enumerate(zip(scenes, starts, goals, rngs)):
            check_rng(rng)
            q = self.query(scene, s, g)
            if q.why:
                out[i] = PlanResult(None, False, q.why, 0.0, {"stage": "none"})
            else:
                queries.append((i, q))
        if not queries:
            return out
        idx = [q[0] for q in queries]
        # one draw from every query's rng, as plan's learned stage takes, the fallback's copies taken
        # before it (as plan takes them); the batched call is seeded by the first draw
        fallback_rngs = {i: _RngBefore(rngs[i]) for i in idx}
        seeds = [int(rngs[i].integers(0, 2**63 - 1)) for i in idx]
        paths = self._learned_batch([scenes[i] for i in idx], np.stack([q.start for _, q in queries]),
                                    np.stack([q.goal for _, q in queries]), seeds[0])
        share = (time.perf_counter() - t0) / len(queries)      # validation and the batched call
        for k, (i, q) in enumerate(queries):
            t_own = time.perf_counter()
            res = self._after_sampling(q, paths[k], fallback_rngs[i], t_own, t_own)
            res.seconds += share
            res.info["batch"] = len(queries)
            if "learned" in res.info.get("stage_seconds", {}):
                res.info["stage_seconds"]["learned"] += share
            out[i] = res
        return out

    def _learned_batch(self, scenes, starts, goals, seed: int) -> np.ndarray:
        """(Q, samples, 64, D) samples of Q queries in one ``sample_batch`` call, ends pinned."""
        gen = torch.Generator().manual_seed(seed)
        kw = self._sampling_options()
        stacked = Scene.stack([sc.to_numpy() for sc in scenes])
        x = self.sampler.sample_batch(stacked, starts, goals, num_samples=self.samples, steps=self.steps,
                                      generator=gen, check_endpoints=False, **kw)
        x = _samples(x, (len(starts), self.samples, N_WAYPOINTS, self.space.dim))
        x[:, :, 0], x[:, :, -1] = starts[:, None], goals[:, None]
        return x

    def _after_sampling(self, query: Query, paths, rng: "_RngBefore", t0, t) -> PlanResult:
        """The rest of ``plan`` once the learned stage's samples (samples, 64, D) exist: ``choose``
        judged by our dense check, else the fallback on ``rng``'s Generator. t0: when the query
        started; t: when its learned stage did."""
        info = {"stage": "none", "stage_seconds": {}, "learned_free": 0, "repairs": 0}
        choice = self.choose(query, paths, info=info, t_learned=t)
        if choice is not None:
            return self._result(choice.path, choice.stage, choice.clearance, info, t0)
        t = time.perf_counter()
        res = self.fall_back(query, rng.generator())
        info["stage_seconds"]["fallback"] = time.perf_counter() - t
        if res.success and res.path is not None:      # the expert's path is refined already: no polish
            path = pin_endpoints(res.path, query.start, query.goal)
            return self._result(path, "fallback", float(self._check(path[None], query)[0]), info, t0)
        return PlanResult(res.path, False, f"every stage failed; fallback: {res.reason}",
                          time.perf_counter() - t0, info)

    def _result(self, path, stage: str, clr: float, info: dict, t0: float) -> PlanResult:
        pos = self.space.path_coordinates(path)
        info.update(stage=stage, clearance=clr, length=float(path_length(pos)),
                    roughness=float(path_roughness(pos)))
        return PlanResult(path, clr >= 0, "" if clr >= 0 else "returned path collides",
                          time.perf_counter() - t0, info)
