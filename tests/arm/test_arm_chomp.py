"""CHOMP in the Panda's joint space: the sphere-SDF cost's gradient, and a plan it frees."""
import pytest

pytest.importorskip("pytorch_kinematics")
pytest.importorskip("pybullet_data")

import numpy as np  # noqa: E402

from lit_symplan.benchmark.streams import heldout_problems_for, scene_for  # noqa: E402
from lit_symplan.geometry.arm_collision import arm_arrays, arm_clearance  # noqa: E402
from lit_symplan.geometry.compiled import scene_arrays  # noqa: E402
from lit_symplan.geometry.panda import panda  # noqa: E402
from lit_symplan.geometry.spaces import space_named  # noqa: E402
from lit_symplan.planners.arm_chomp import ArmCHOMP, obstacle_cost_grad  # noqa: E402

ARM = space_named("panda")


def cost(q, scene, eps=0.2):
    arrs = scene_arrays(scene)
    full = arm_arrays() + arrs + (arrs[1].shape[0], arrs[3].shape[0])
    S = len(arm_arrays()[6])
    g = np.empty(7)
    c = obstacle_cost_grad(q, eps, *full, np.empty((panda().n_frames, 4, 4)), np.empty((S, 3)),
                           np.empty((S, 7, 3)), g)
    return c, g


def test_cost_gradient_matches_finite_differences():
    scene = scene_for(ARM, 250)
    rng = np.random.default_rng(0)
    for _ in range(3):
        q = rng.uniform(panda().lower, panda().upper)
        c, g = cost(q, scene)
        fd = np.array([(cost(q + 1e-6 * e, scene)[0] - cost(q - 1e-6 * e, scene)[0]) / 2e-6
                       for e in np.eye(7)])
        assert c > 0 and np.abs(fd - g).max() < 1e-5 * max(1.0, np.abs(g).max())


def test_chomp_frees_a_colliding_straight_line():
    p = heldout_problems_for(ARM, [251], 1, 0)[0]               # straight interpolation collides here
    scene = scene_for(ARM, 251)
    straight = p.start + np.linspace(0, 1, 64)[:, None] * (p.goal - p.start)
    assert arm_clearance(straight, scene) < 0
    r = ArmCHOMP().plan(scene, p.start, p.goal)
    assert r.success and arm_clearance(r.path, scene) >= 0
    assert np.array_equal(r.path[0], p.start) and np.array_equal(r.path[-1], p.goal)
    ARM.check("path", r.path)
    with pytest.raises(ValueError, match="eta"):
        ArmCHOMP(eta=0)
