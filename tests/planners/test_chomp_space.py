"""CHOMP in a state space's own coordinates (``planners.chomp_space``): it frees a pose path
through an obstacle on the pose tangent, and the hybrid repairs and polishes arm paths with it."""
import numpy as np
import pytest
import torch

from lit_symplan.geometry.scene import Scene
from lit_symplan.geometry.spaces import SE3Poses, space_named
from lit_symplan.planners import Hybrid
from lit_symplan.planners.chomp_space import SpaceCHOMP, chomp_for, polish_for


def one_sphere():
    return Scene(sphere_centers=np.array([[0.0, 0.0, 0.0]]), sphere_radii=np.array([0.12]),
                 box_centers=np.zeros((0, 3)), box_half_extents=np.zeros((0, 3)),
                 box_rotations=np.zeros((0, 3, 3)))


def test_pose_chomp_frees_a_geodesic_through_a_sphere():
    sp = SE3Poses()
    s = np.array([-0.6, 0.02, 0.01, 1.0, 0.0, 0.0, 0.0])
    g = np.array([0.6, 0.0, 0.0, np.cos(np.pi / 8), 0.0, 0.0, np.sin(np.pi / 8)])    # and a turn
    line = sp.geodesic(torch.as_tensor(s)[None], torch.as_tensor(g)[None], 64)[0].numpy()
    c = chomp_for(sp)
    assert c.clearance(line, one_sphere()) < 0
    r = c.plan(one_sphere(), s, g)
    assert r.success and c.clearance(r.path, one_sphere()) >= 0 and r.info["iters"] < 300
    assert np.array_equal(r.path[0], s) and np.array_equal(r.path[-1], g)
    assert np.allclose(np.linalg.norm(r.path[:, 3:], axis=1), 1.0, atol=1e-12)      # unit quaternions


def test_bad_input():
    with pytest.raises(ValueError, match="space must be a StateSpace"):
        SpaceCHOMP("se3")
    with pytest.raises(ValueError, match="eta must be positive"):
        SpaceCHOMP(SE3Poses(), eta=0)
    with pytest.raises(ValueError, match=r"path must have shape \(N>=3, 7\)"):
        chomp_for(SE3Poses()).optimize(np.zeros((64, 3)), one_sphere())
    p = polish_for(SE3Poses(), 4)
    assert p.iters == 4 and p.check_every == 0 and not p.stop_when_free


class Straight:
    """A sampler-shaped stand-in in the arm's space: every sample is the straight joint path."""
    space = space_named("panda")

    def sample(self, scene, start, goal, num_samples=20, steps=8, generator=None, **kw):
        t = torch.linspace(0, 1, 64, dtype=torch.float64)[None, :, None]
        s, g = (torch.as_tensor(v, dtype=torch.float64) for v in (start, goal))
        return (s + t * (g - s)).expand(num_samples, 64, 7).clone()


def test_the_hybrid_repairs_and_polishes_arm_paths_in_joint_space():
    pytest.importorskip("pytorch_kinematics")
    pytest.importorskip("pybullet_data")
    from lit_symplan.benchmark.streams import heldout_problems_for, scene_for
    arm = space_named("panda")
    p = heldout_problems_for(arm, [251], 1, 0)[0]               # straight interpolation collides here
    scene = scene_for(arm, 251)
    h = Hybrid(Straight(), samples=2, steps=1, repair_from=1, polish=3)
    assert isinstance(h.repair, SpaceCHOMP) and h.repair.space == arm and h.polish.space == arm
    res = h.plan(scene, p.start, p.goal, np.random.default_rng(0))
    assert res.success and res.info["stage"] == "repair" and res.info["repairs"] == 1
    assert "polished" in res.info and "polish" in res.info["stage_seconds"]
    assert np.array_equal(res.path[0], p.start) and np.array_equal(res.path[-1], p.goal)
    env = np.zeros(1, np.int64)
    assert arm.clearance(res.path[None], env, Scene.stack([scene]))[0] >= 0
    arm.check("path", res.path)
    # negative control: without the repair stage the same query needs the fallback
    nofix = Hybrid(Straight(), samples=2, steps=1, repair_from=0).plan(scene, p.start, p.goal,
                                                                        np.random.default_rng(0))
    assert nofix.info["stage"] == "fallback"


def test_patience_stops_a_stalled_run_and_only_that():
    """A run that no longer raises its clearance stops after ``patience`` checks, counted in
    checks; a run that frees its path, or patience 0, is what it was."""
    sp = SE3Poses()
    s = np.array([-0.6, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    g = np.array([0.6, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    line = sp.geodesic(torch.as_tensor(s)[None], torch.as_tensor(g)[None], 64)[0].numpy()
    stuck = dict(eta=1e9, iters=60, check_every=5)          # steps too small to move the path
    stalled = SpaceCHOMP(sp, patience=3, **stuck).optimize(line, one_sphere())
    assert not stalled.free and stalled.iters == 15          # 3 checks after the first
    assert SpaceCHOMP(sp, **stuck).optimize(line, one_sphere()).iters == 60
    freed = chomp_for(sp, patience=3).optimize(line, one_sphere())
    plain = chomp_for(sp).optimize(line, one_sphere())
    assert freed.free and freed.iters == plain.iters and np.array_equal(freed.path, plain.path)
    with pytest.raises(ValueError, match="patience counts the dense checks"):
        SpaceCHOMP(sp, patience=2, check_every=0)
    with pytest.raises(ValueError, match="min_gain must be >= 0"):
        SpaceCHOMP(sp, patience=2, min_gain=-1.0)
    assert chomp_for(space_named("panda")).patience == 10


class NoFallback:
    """A fallback that gives up at once (the test is about the repair before it)."""
    name = "none"

    def plan(self, scene, start, goal, rng):
        from lit_symplan.planners.base import PlanResult
        return PlanResult(None, False, "no fallback in this test", 0.0)


def test_the_hybrid_counts_a_space_repair_given_up_by_its_patience():
    """``info["stalled"]`` counts a space CHOMP's early stop as it counts the point mass's
    ``repair_stall``; without patience the same stuck repair runs its iterations and is not counted."""
    pytest.importorskip("pytorch_kinematics")
    pytest.importorskip("pybullet_data")
    from lit_symplan.benchmark.streams import heldout_problems_for, scene_for
    arm = space_named("panda")
    p = heldout_problems_for(arm, [251], 1, 0)[0]               # straight interpolation collides here
    scene = scene_for(arm, 251)
    stuck = dict(eta=1e9, iters=60, check_every=5)              # steps too small to move the path
    counts = []
    for patience in (3, 0):
        repair = SpaceCHOMP(arm, patience=patience, **stuck)
        h = Hybrid(Straight(), samples=1, steps=1, repair_from=1, repair=repair, fallback=NoFallback())
        res = h.plan(scene, p.start, p.goal, np.random.default_rng(0))
        assert res.info["repairs"] == 1 and res.info["stage"] == "none" and not res.success
        counts.append(res.info["stalled"])
    assert counts == [1, 0]
