"""The hybrid planner: learned samples behind the dense check, CHOMP repair, expert fallback.

Stand-in samplers make each stage happen on purpose: straight lines through an obstacle (no
sample is free, so the repair or the fallback must solve it), and a mix of colliding and free
paths (the learned stage returns the best free one)."""

import numpy as np
import pytest
import torch
from helpers import blocked_problems, reference_clearance

from lit_symplan.geometry.scene import Scene
from lit_symplan.planners import CHOMP, Hybrid
from lit_symplan.planners.quality import path_length, path_roughness


def wall_and_sphere() -> Scene:
    """A sphere of radius 0.3 at the origin on the line from (-0.8, 0, 0) to (0.8, 0, 0)."""
    return Scene(
        np.zeros((1, 3)), np.array([0.3]), np.full((1, 3), 0.9), np.full((1, 3), 0.05), np.eye(3)[None]
    )


START, GOAL = np.array([-0.8, 0.0, 0.0]), np.array([0.8, 0.0, 0.0])


def arc(height: float, n: int = 64) -> np.ndarray:
    t = np.linspace(0, 1, n)[:, None]
    x = START + t * (GOAL - START)
    x[:, 2] += height * np.sin(np.pi * t[:, 0])
    return x


class FixedPaths:
    """A sampler-shaped stand-in: returns the given paths (cycled to num_samples), records its calls."""

    def __init__(self, paths):
        self.paths = np.asarray(paths, np.float64)
        self.calls = []

    def sample(self, scene, start, goal, num_samples=20, steps=8, generator=None, **kw):
        self.calls.append({"num_samples": num_samples, "steps": steps, **kw})
        idx = np.arange(num_samples) % len(self.paths)
        x = self.paths[idx].copy()
        x[:, 0], x[:, -1] = start, goal
        return torch.as_tensor(x)


def straight_through():
    return FixedPaths([arc(0.0), arc(0.02), arc(-0.03)])  # all through the sphere


def test_no_free_sample_is_repaired_by_chomp_and_the_stage_recorded():
    scene = wall_and_sphere()
    h = Hybrid(straight_through(), samples=6)
    res = h.plan(scene, START, GOAL, np.random.default_rng(0))
    assert res.success and reference_clearance(res.path, scene) >= 0
    info = res.info
    assert info["stage"] == "repair" and info["learned_free"] == 0 and info["repairs"] >= 1
    assert set(info["stage_seconds"]) == {"learned", "repair"}
    assert info["length"] == pytest.approx(float(path_length(res.path)))
    assert info["roughness"] == pytest.approx(float(path_roughness(res.path)))
    assert info["clearance"] >= 0 and res.seconds >= sum(info["stage_seconds"].values()) * 0.999
    assert np.array_equal(res.path[0], START) and np.array_equal(res.path[-1], GOAL)


@pytest.mark.parametrize(
    "repair_from,repair", [(0, None), (3, CHOMP(iters=1))], ids=["no-repair", "weak-repair"]
)
def test_when_the_repair_fails_the_fallback_solves_it(repair_from, repair):
    scene = wall_and_sphere()
    h = Hybrid(straight_through(), samples=6, repair_from=repair_from, repair=repair)
    res = h.plan(scene, START, GOAL, np.random.default_rng(0))
    assert res.success and reference_clearance(res.path, scene) >= 0
    assert res.info["stage"] == "fallback" and res.info["repairs"] == repair_from
    assert "fallback" in res.info["stage_seconds"]


def test_learned_stage_returns_the_best_free_sample():
    scene = wall_and_sphere()
    paths = [arc(0.0), arc(0.45), arc(0.6), arc(-0.8)]  # one colliding, three free of different length
    clr = [reference_clearance(p, scene) for p in paths]
    assert clr[0] < 0 and min(clr[1:]) >= 0 and clr[3] > clr[2] > clr[1]
    shortest = Hybrid(FixedPaths(paths), samples=4).plan(scene, START, GOAL, np.random.default_rng(0))
    assert shortest.info["stage"] == "learned" and shortest.info["learned_free"] == 3
    assert np.allclose(shortest.path, paths[1])
    widest = Hybrid(FixedPaths(paths), samples=4, select="clearance").plan(
        scene, START, GOAL, np.random.default_rng(0)
    )
    assert np.allclose(widest.path, paths[3])


def test_the_sampler_gets_samples_steps_and_guidance():
    from lit_symplan.objectives.guidance import CollisionGuidance

    s = FixedPaths([arc(0.6)])
    g = CollisionGuidance(weight=0.5)
    Hybrid(s, samples=7, steps=3, guidance=g, precision="32").plan(
        wall_and_sphere(), START, GOAL, np.random.default_rng(0)
    )
    assert s.calls == [{"num_samples": 7, "steps": 3, "guidance": g, "precision": "32"}]
    s2 = FixedPaths([arc(0.6)])
    Hybrid(s2).plan(wall_and_sphere(), START, GOAL, np.random.default_rng(0))
    assert s2.calls == [{"num_samples": 20, "steps": 8}]  # no guidance unless given
    s3 = FixedPaths([arc(0.6)])
    h = Hybrid(s3, samples=2, temperature=0.5)
    h.plan(wall_and_sphere(), START, GOAL, np.random.default_rng(0))
    assert s3.calls == [{"num_samples": 2, "steps": 8, "temperature": 0.5}]
    assert h.describe()["temperature"] == 0.5 and Hybrid(s2).describe()["temperature"] == 1.0


def test_the_temperature_reaches_a_real_planners_prior():
    """Through a real (untrained) Planner: the hybrid's learned stage at temperature T draws what
    ``Planner.sample(temperature=T)`` draws from the same generator state, and not what T = 1 draws."""
    from lit_symplan import Planner

    torch.manual_seed(0)
    planner = Planner.from_config("configs/cells/reduced.yaml", "configs/scale/tiny.yaml")
    scene, p = blocked_problems(1)[0]
    seed = int(np.random.default_rng(5).integers(0, 2**63 - 1))      # the draw learned() takes
    want = planner.sample(scene, p.start, p.goal, num_samples=3, steps=2,
                          generator=torch.Generator().manual_seed(seed), temperature=0.5).double().numpy()
    cold, warm = (Hybrid(planner, samples=3, steps=2, **kw) for kw in ({"temperature": 0.5}, {}))
    got = cold.learned(cold.query(scene, p.start, p.goal), np.random.default_rng(5))
    warm = warm.learned(warm.query(scene, p.start, p.goal), np.random.default_rng(5))
    assert np.allclose(got[:, 1:-1], want[:, 1:-1], atol=1e-6)
    assert not np.allclose(warm[:, 1:-1], want[:, 1:-1], atol=1e-3)


def test_untrained_planner_on_held_out_problems_is_always_solved_and_deterministic():
    """A real (untrained) Planner: whatever its samples, every blocked held-out query is solved,
    and the same rng state gives the same path (the classical stages stop on iteration counts)."""
    from lit_symplan import Planner

    torch.manual_seed(0)
    h = Hybrid(
        Planner.from_config("configs/cells/reduced.yaml", "configs/scale/tiny.yaml"), samples=4, steps=2
    )
    for scene, p in blocked_problems(3):
        a = h.plan(scene, p.start, p.goal, np.random.default_rng([0, 1]))
        b = h.plan(scene, p.start, p.goal, np.random.default_rng([0, 1]))
        assert a.success and reference_clearance(a.path, scene) >= 0
        assert a.info["stage"] in ("learned", "repair", "fallback")
        assert np.array_equal(a.path, b.path) and a.info["stage"] == b.info["stage"]


def test_bad_input():
    s = straight_through()
    for kw, msg in [
        (dict(select="fastest"), "select must be one of"),
        (dict(samples=0), "samples must be"),
        (dict(repair_from=-1), "repair_from must be"),
        (dict(steps=1.5), "steps must be"),
        (dict(repair="chomp"), "repair must be a CHOMP"),
        (dict(fallback=3), "fallback must have"),
        (dict(guidance=0.5), "guidance must be a CostGuidance"),
        (dict(temperature=0.0), "temperature must be a finite number > 0"),
    ]:
        with pytest.raises(ValueError, match=msg):
            Hybrid(s, **kw)
    with pytest.raises(ValueError, match="sampler must have a sample"):
        Hybrid(object())
    with pytest.raises(ValueError, match="rng must be"):
        Hybrid(s).plan(wall_and_sphere(), START, GOAL, 0)
    res = Hybrid(s).plan(wall_and_sphere(), np.zeros(3), GOAL, np.random.default_rng(0))
    assert not res.success and res.reason == "start in collision" and s.calls == []


class Scrambling(CHOMP):
    """A polish that ruins every path (returns the straight line through the sphere)."""

    def optimize(self, path, scene, track=False):
        r = super().optimize(path, scene)
        r.path = arc(0.0)
        return r


def test_polish_refines_the_learned_and_the_repaired_path_but_not_the_fallbacks():
    from lit_symplan.planners.common import as_arrays, pin_endpoints
    from lit_symplan.planners.hybrid import default_polish

    scene = wall_and_sphere()
    free = arc(0.45)
    raw = Hybrid(FixedPaths([arc(0.0), free]), samples=2).plan(scene, START, GOAL, np.random.default_rng(0))
    assert raw.info["stage"] == "learned" and np.allclose(raw.path, free) and "polished" not in raw.info
    h = Hybrid(FixedPaths([arc(0.0), free]), samples=2, polish=15)
    res = h.plan(scene, START, GOAL, np.random.default_rng(0))
    want = pin_endpoints(default_polish(15).optimize(free, as_arrays(scene)).path, START, GOAL)
    assert res.info["stage"] == "learned" and res.info["polished"] is True
    assert np.allclose(res.path, want) and not np.allclose(res.path, free)
    assert reference_clearance(res.path, scene) >= 0
    assert res.info["clearance"] == pytest.approx(reference_clearance(res.path, scene), abs=1e-3)
    assert "polish" in res.info["stage_seconds"] and h.describe()["polish_iters"] == 15
    assert Hybrid(FixedPaths([free])).describe()["polish_iters"] == 0
    rep = Hybrid(straight_through(), samples=3, polish=15).plan(scene, START, GOAL, np.random.default_rng(0))
    assert rep.info["stage"] == "repair" and "polished" in rep.info and rep.success
    fb = Hybrid(straight_through(), samples=3, repair_from=0, polish=15).plan(
        scene, START, GOAL, np.random.default_rng(0))
    assert fb.info["stage"] == "fallback" and "polished" not in fb.info and fb.success


def test_a_polish_that_collides_is_not_taken():
    scene = wall_and_sphere()
    free = arc(0.45)
    res = Hybrid(FixedPaths([free]), samples=1, polish=Scrambling(iters=5)).plan(
        scene, START, GOAL, np.random.default_rng(0))
    assert res.success and res.info["polished"] is False and np.allclose(res.path, free)


def test_polish_bad_input_and_poses():
    from lit_symplan.geometry import SE3Poses

    s = straight_through()
    for bad in (-1, 2.5, True, "15"):
        with pytest.raises(ValueError, match="polish must be an integer >= 0"):
            Hybrid(s, polish=bad)
    assert Hybrid(s, polish=0).polish is None                  # 0 is none
    from lit_symplan.planners.chomp_space import SpaceCHOMP

    poses = FixedPaths(np.zeros((1, 64, 7)))
    poses.space = SE3Poses()
    h = Hybrid(poses, polish=15)                               # poses: CHOMP on the pose tangent
    assert isinstance(h.polish, SpaceCHOMP) and h.polish.space == SE3Poses() and h.polish.iters == 15
    assert isinstance(h.repair, SpaceCHOMP) and h.repair_from == 3 and h.describe()["polish_iters"] == 15
    with pytest.raises(ValueError, match="polish: a CHOMP in Euclidean3"):
        Hybrid(poses, polish=CHOMP(iters=5))                   # the point mass's CHOMP on poses: refused
    with pytest.raises(ValueError, match="repair: a CHOMP in SE3Poses"):
        Hybrid(straight_through(), repair=SpaceCHOMP(SE3Poses()))
    assert Hybrid(poses, polish=0).polish is None


def test_the_fallback_plans_with_the_rng_the_expert_alone_would_get():
    """The learned stage draws its seed from the query's rng; the fallback gets a copy taken before
    that draw, so it returns exactly the expert's path on that rng (one rng-dependent expert)."""
    from lit_symplan.planners import Expert
    from lit_symplan.planners.experts import expert_for
    scene = wall_and_sphere()
    paths = {}
    for seed in (3, 4):
        h = Hybrid(straight_through(), samples=3, repair_from=0)
        res = h.plan(scene, START, GOAL, np.random.default_rng(seed))
        alone = expert_for(h.space).plan(scene, START, GOAL, np.random.default_rng(seed))
        assert isinstance(h.fallback, Expert) and res.info["stage"] == "fallback" and alone.success
        assert np.array_equal(res.path, alone.path)
        batched = h.plan_batch([scene], START[None], GOAL[None], [np.random.default_rng(seed)])[0]
        assert np.array_equal(batched.path, alone.path)
        paths[seed] = res.path
    assert not np.array_equal(paths[3], paths[4])          # the expert's path does depend on the rng
