"""CHOMP in the Panda's joint space (``SpaceCHOMP`` on ``ArmJoints``): the sphere-SDF cost's
gradient (scene and self pairs), the compiled arm cost against the generic body-point path, the
self-contact term against a slow reference (the sphere pairs and the link 5 / wrist table), and
a plan it frees."""
import pytest

pytest.importorskip("pytorch_kinematics")
pytest.importorskip("pybullet_data")

import numpy as np  # noqa: E402

from lit_symplan.benchmark.streams import heldout_problems_for, scene_for  # noqa: E402
from lit_symplan.geometry.arm_collision import arm_clearance  # noqa: E402
from lit_symplan.geometry.compiled import batched_scene_arrays  # noqa: E402
from lit_symplan.geometry.panda import panda  # noqa: E402
from lit_symplan.geometry.point_costs import CHOMP_COST, HINGE  # noqa: E402
from lit_symplan.geometry.scene import Scene  # noqa: E402
from lit_symplan.geometry.spaces import StateSpace, space_named  # noqa: E402
from lit_symplan.planners.arm_chomp import ArmCHOMP  # noqa: E402

ARM = space_named("panda")


def cost(q, scene, eps=0.2):
    arrays = batched_scene_arrays(Scene.stack([scene]))
    c, g = ARM.collision_cost(q[None, None], arrays, CHOMP_COST, eps, self_eps=eps)
    return float(c[0, 0]), g[0, 0]


def test_cost_gradient_matches_finite_differences():
    scene = scene_for(ARM, 250)
    rng = np.random.default_rng(0)
    for _ in range(3):
        q = rng.uniform(panda().lower, panda().upper)
        c, g = cost(q, scene)
        fd = np.array([(cost(q + 1e-6 * e, scene)[0] - cost(q - 1e-6 * e, scene)[0]) / 2e-6
                       for e in np.eye(7)])
        assert c > 0 and np.abs(fd - g).max() < 1e-5 * max(1.0, np.abs(g).max())


@pytest.mark.parametrize("kind,param", [(HINGE, 0.1), (CHOMP_COST, 0.15)])
def test_compiled_arm_cost_equals_the_body_point_path(kind, param):
    """The fused kernel (one forward kinematics a configuration) against ``StateSpace``'s own
    composition: body points, the point costs, the Jacobian pull-back."""
    rng = np.random.default_rng(1)
    q = rng.uniform(panda().lower, panda().upper, size=(1, 9, 7))
    arrays = batched_scene_arrays(Scene.stack([scene_for(ARM, 251)]))
    c, g = ARM.collision_cost(q, arrays, kind, param)
    c0, g0 = StateSpace.collision_cost(ARM, q, arrays, kind, param)
    assert c.sum() > 0 and np.allclose(c, c0, atol=1e-12) and np.allclose(g, g0, atol=1e-12)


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



@pytest.mark.parametrize("kind,param", [(HINGE, 0.04), (CHOMP_COST, 0.15)])
def test_the_culled_cost_kernel_is_every_terms_sum(kind, param):
    """The cost kernel measures an obstacle against a sphere group only when the group's centre
    bound is within the threshold: on configurations near and far from the clutter of four scenes
    (a row each) it is the generic composition's cost and gradient."""
    rng = np.random.default_rng(2)
    q = rng.uniform(panda().lower, panda().upper, size=(4, 40, 7))
    arrays = batched_scene_arrays(Scene.stack([scene_for(ARM, e) for e in (250, 251, 252, 253)]))
    c, g = ARM.collision_cost(q, arrays, kind, param)
    c0, g0 = StateSpace.collision_cost(ARM, q, arrays, kind, param)
    assert (c > 0).any() and ((c == 0).any() or kind == CHOMP_COST)     # both sides of the hinge
    assert np.allclose(c, c0, atol=1e-12) and np.allclose(g, g0, atol=1e-12)


def test_the_self_contact_cost_is_the_sphere_pairs_and_the_wrist_table():
    # CHOMP's self term against a slow reference: chomp_cost of every sphere pair's distance (numpy,
    # from PandaModel.fk) plus chomp_cost of the table's interpolated link 5 / wrist distance
    from lit_symplan.geometry.panda_spheres import panda_spheres
    from lit_symplan.geometry.point_costs import chomp_cost
    from lit_symplan.geometry.wrist_table import interpolate, wrist_table
    S, W, m, eps = panda_spheres(), wrist_table(), panda(), 0.05
    q = np.random.default_rng(3).uniform(m.lower, m.upper, size=(1, 20, 7))
    q[0, :10, 5] = np.linspace(0.0, 0.8, 10)                        # near the wrist's fold too
    arrays = batched_scene_arrays(Scene.stack([scene_for(ARM, 250)]))
    c1, g1 = ARM.collision_cost(q, arrays, CHOMP_COST, eps, self_eps=eps)
    c0, g0 = ARM.collision_cost(q, arrays, CHOMP_COST, eps)
    T = m.fk(q[0])[:, S.frame]
    x = np.einsum("bsij,sj->bsi", T[..., :3, :3], S.centre) + T[..., :3, 3]
    a, b = S.self_pairs[:, 0], S.self_pairs[:, 1]
    d = np.linalg.norm(x[:, a] - x[:, b], axis=-1) - S.radius[a] - S.radius[b]
    wrist = np.array([interpolate(v[5], v[6], W.table, W.params) for v in q[0]])
    ref = np.array([sum(chomp_cost(v, eps)[0] for v in row) for row in d])
    ref += np.array([chomp_cost(v, eps)[0] for v in wrist[:, 0]])
    assert np.allclose(c1[0] - c0[0], ref, atol=1e-9)
    assert np.sum([chomp_cost(v, eps)[0] > 0 for v in wrist[:, 0]]) >= 5    # the table's term is active
