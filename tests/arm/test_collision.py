"""The Panda's sphere cover and dense check: covering the meshes, agreeing with the mesh judge."""
import pytest

pytest.importorskip("pytorch_kinematics")
pytest.importorskip("pybullet")

import numpy as np  # noqa: E402

from lit_symplan.benchmark.tabletop import make_tabletop_scene  # noqa: E402
from lit_symplan.geometry.arm_collision import (  # noqa: E402
    arm_arrays,
    arm_clearance,
    configuration_clearance,
    segment_free,
)
from lit_symplan.geometry.compiled import scene_arrays  # noqa: E402
from lit_symplan.geometry.mesh_judge import PandaMeshJudge  # noqa: E402
from lit_symplan.geometry.panda import panda  # noqa: E402
from lit_symplan.geometry.panda_spheres import fit_spheres, link_collision_points, panda_spheres  # noqa: E402
from lit_symplan.geometry.scene import Scene  # noqa: E402


def empty_scene():
    return Scene(np.full((1, 3), 50.0), np.array([0.1]), np.zeros((0, 3)), np.zeros((0, 3)),
                 np.zeros((0, 3, 3)))


def test_spheres_cover_every_collision_mesh_vertex():
    S = panda_spheres()
    for name, V in link_collision_points().items():
        f = panda().frame(name)
        C, r = S.centre[S.frame == f], S.radius[S.frame == f]
        excess = np.min(np.linalg.norm(V[:, None] - C[None], axis=2) - r[None], axis=1)
        assert excess.max() <= 0, name


def test_fit_refuses_no_spheres():
    with pytest.raises(ValueError, match="k=0"):
        fit_spheres(np.random.rand(10, 3), 0)


def test_reach_bounds_sphere_motion():
    # |c_s(a) - c_s(b)| <= sum_j reach[s, j] |b_j - a_j| along random joint-space steps
    S, m = panda_spheres(), panda()
    rng = np.random.default_rng(1)
    a = rng.uniform(m.lower, m.upper, size=(300, 7))
    b = np.clip(a + rng.normal(scale=0.2, size=a.shape), m.lower, m.upper)
    Ta, Tb = m.fk(a)[:, S.frame], m.fk(b)[:, S.frame]
    ca = np.einsum("bsij,sj->bsi", Ta[..., :3, :3], S.centre) + Ta[..., :3, 3]
    cb = np.einsum("bsij,sj->bsi", Tb[..., :3, :3], S.centre) + Tb[..., :3, 3]
    bound = np.abs(b - a) @ S.reach.T                                    # (B, S)
    assert np.all(np.linalg.norm(cb - ca, axis=-1) <= bound + 1e-12)


def test_clearance_sign_and_dense_check():
    scene = make_tabletop_scene(250)
    m = panda()
    q = np.random.default_rng(2).uniform(m.lower, m.upper, size=(200, 7))
    c = configuration_clearance(q, scene)
    assert c.shape == (200,) and (c < 0).any() and (c >= 0).any()
    # a path's clearance is at most that of each of its waypoints, and equals it for one waypoint
    path = q[:2]
    assert arm_clearance(path, scene) <= c[:2].min() + 1e-12
    assert np.isclose(arm_clearance(q[:1], scene), c[0])


def test_segment_free_agrees_with_the_dense_check():
    scene = make_tabletop_scene(251)
    m = panda()
    rng = np.random.default_rng(3)
    arrs = scene_arrays(scene)
    full = arm_arrays() + arrs + (arrs[1].shape[0], arrs[3].shape[0])
    n_free = 0
    for _ in range(40):
        a = rng.uniform(m.lower, m.upper)
        b = np.clip(a + rng.normal(scale=0.4, size=7), m.lower, m.upper)
        cont = segment_free(a, b, 0.0, 1e-4, *full)
        dense = arm_clearance(np.stack([a, b]), scene, spacing=0.002) >= 0
        if cont:
            assert dense                       # continuous free => every dense sample free
            n_free += 1
    assert n_free > 0


@pytest.mark.parametrize("bad,match", [(np.zeros((4, 6)), r"\(\.\.\., N, 7\)"),
                                       (np.full((2, 7), np.nan), "NaN")])
def test_bad_paths_are_named(bad, match):
    with pytest.raises(ValueError, match=match):
        arm_clearance(bad, empty_scene())


def judged(n_paths, seed):
    """Random short joint-space paths in held-out scenes -> (ours free (n,), judge collides (n,))."""
    m = panda()
    rng = np.random.default_rng(seed)
    ours, judge = [], []
    for i in range(n_paths):
        scene = make_tabletop_scene(250 + i % 50)
        a = rng.uniform(m.lower, m.upper)
        b = np.clip(a + rng.normal(scale=0.3, size=7), m.lower, m.upper)
        path = a + np.linspace(0, 1, 8)[:, None] * (b - a)
        ours.append(bool(arm_clearance(path, scene) >= 0))
        with PandaMeshJudge(scene) as J:
            judge.append(J.path_collides(path) if ours[-1] else J.collides(a))
    return np.array(ours), np.array(judge)


def test_no_path_we_call_free_collides_for_the_mesh_judge():
    ours, judge = judged(30, seed=4)
    assert ours.sum() >= 5
    assert not np.any(ours & judge)


def test_judge_sees_a_collision_we_see():
    # negative control: the judge is not blind. The arm folded onto the table collides for both.
    scene = make_tabletop_scene(250)
    q = np.array([0.0, 1.7, 0.0, -0.2, 0.0, 1.0, 0.0])
    assert configuration_clearance(q, scene) < 0
    with PandaMeshJudge(scene) as J:
        assert J.collides(q)


def test_a_path_outside_the_joint_limits_is_not_free():
    m = panda()
    q = np.zeros((2, 7))
    q[:, 3], q[:, 5] = -1.5, 1.5                      # a free pose in an empty scene
    assert arm_clearance(q, empty_scene()) >= 0
    q[1, 0] = m.upper[0] + 0.2
    assert np.isclose(arm_clearance(q, empty_scene()), -0.2)
