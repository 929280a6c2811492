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
from lit_symplan.geometry.panda_spheres import (  # noqa: E402
    _hull_samples,
    fit_spheres,
    link_collision_points,
    panda_spheres,
    shortfall,
)
from lit_symplan.geometry.scene import Scene  # noqa: E402
from lit_symplan.geometry.wrist_table import BODIES, wrist_table, wrist_term  # noqa: E402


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


def test_spheres_cover_a_fresh_dense_sample_of_every_hull():
    # the cell radii cover the fit's own samples only; the growth by the shortfall measured on a
    # second sample is what covers the rest of the hull (0.6-1.1 mm with SLACK; fresh seed here)
    S = panda_spheres()
    for name, V in link_collision_points().items():
        f = panda().frame(name)
        keep = S.frame == f
        P = _hull_samples(V, 12000, np.random.default_rng(99))
        assert shortfall(P, S.centre[keep], S.radius[keep]) <= 0, name


def self_clearance(q, pairs):
    """min over the sphere pairs of |c_a - c_b| - r_a - r_b at configurations q (B, 7), from fk."""
    S = panda_spheres()
    T = panda().fk(q)[:, S.frame]
    c = np.einsum("bsij,sj->bsi", T[..., :3, :3], S.centre) + T[..., :3, 3]
    a, b = pairs[:, 0], pairs[:, 1]
    return (np.linalg.norm(c[:, a] - c[:, b], axis=-1) - S.radius[a] - S.radius[b]).min(axis=1)


def wrist_clearance(q):
    W = wrist_table()
    return np.array([wrist_term(x, W.table, W.params) for x in q])


def test_self_clearance_is_the_sphere_pairs_and_the_wrist_table():
    S, m = panda_spheres(), panda()
    q = np.random.default_rng(5).uniform(m.lower, m.upper, size=(300, 7))
    ours = configuration_clearance(q, empty_scene())       # the scene's one sphere is 50 m away
    spheres, wrist = self_clearance(q, S.self_pairs), wrist_clearance(q)
    assert np.allclose(ours, np.minimum(spheres, wrist), atol=1e-12)
    assert (ours < 0).any() and (ours >= 0).any()
    assert (wrist < spheres).any() and (spheres < wrist).any()      # each term is the minimum somewhere


def test_sphere_pairs_are_the_bodies_two_apart_but_link5_and_the_wrist():
    S = panda_spheres()
    a, b = np.triu_indices(S.n, 1)
    pair = np.sort(np.stack([S.body[a], S.body[b]], 1), axis=1)
    want = (pair[:, 1] - pair[:, 0] >= 2) & ~np.all(pair == sorted(BODIES), axis=1)
    assert {tuple(p) for p in S.self_pairs.tolist()} == {(int(x), int(y)) for x, y in zip(a[want], b[want])}
    assert S.moving.sum() == S.n - np.sum(S.body == 0)


@pytest.mark.slow
def test_no_configuration_we_call_free_self_collides_for_the_mesh_judge():
    # 2,000 random configurations, no clutter: every one the check calls free has no mesh contact
    # between any two links (URDF parent/child and one-body pairs aside). Negative control: the
    # same check without the link 5 / wrist table calls some mesh contacts free.
    S, m = panda_spheres(), panda()
    q = np.random.default_rng(6).uniform(m.lower, m.upper, size=(2000, 7))
    ours = configuration_clearance(q, empty_scene()) >= 0
    with PandaMeshJudge(empty_scene()) as J:
        depth = np.array([J.self_contact(x) for x in q])
    assert ours.sum() > 800 and (depth < 0).sum() > 100
    assert not np.any(ours & (depth < 0))
    without = self_clearance(q, S.self_pairs) >= 0
    assert np.sum(without & (depth < 0)) > 20


def test_the_judge_sees_link5_against_the_hand():
    # the judge is not blind to the pair: the wrist folded back (q6 = 0) onto link 5
    with PandaMeshJudge(empty_scene()) as J:
        q = np.array([0.0, 0.0, 0.0, -1.5, 0.0, 0.0, 0.0])
        assert J.self_contact(q) < -0.01
        q[5] = 2.0
        assert J.self_contact(q) == 0.0
    assert configuration_clearance(np.array([0.0, 0.0, 0.0, -1.5, 0.0, 0.0, 0.0]), empty_scene()) < 0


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
    ours, judge = judged(50, seed=4)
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


def every_substep_clearance(path, scene, spacing=0.01):
    """The dense check by its definition (module docstring of ``arm_collision``): every sub-step
    configuration of every segment measured whole by ``configuration_clearance``, the minimum."""
    reach = panda_spheres().reach
    qs = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(np.ceil((reach @ np.abs(b - a)).max() / spacing)))
        qs.append(a + (np.arange(1, n + 1) / n)[:, None] * (b - a))
    return float(configuration_clearance(np.concatenate(qs), scene).min())


def test_the_pruned_dense_check_is_the_minimum_over_every_substep():
    # pruned_clearance skips the terms its bounds keep above the running minimum: the value must be
    # the full minimum, on free paths, colliding ones, and ones that collide only between waypoints
    m = panda()
    rng = np.random.default_rng(5)
    between = 0
    for e in range(250, 254):
        scene = make_tabletop_scene(e)
        q = rng.uniform(m.lower, m.upper, size=(400, 7))
        free = q[configuration_clearance(q, scene) >= 0]
        paths = [free[i:i + 2] for i in range(0, 16, 2)]                  # free ends, any segment
        paths += [q[i:i + 2 + i % 3] for i in range(0, 12, 3)]             # colliding waypoints too
        for path in paths:
            ours = float(arm_clearance(path, scene))
            assert abs(ours - every_substep_clearance(path, scene)) < 1e-12
            between += bool(ours < 0 and configuration_clearance(path, scene).min() >= 0)
    assert between >= 3                              # some collide only between waypoints


def test_the_stopping_dense_check_keeps_the_sign():
    # the OMPL checkers stop at the first segment below 0: the sign is the full check's
    from lit_symplan.geometry.arm_collision import path_clearance
    m = panda()
    rng = np.random.default_rng(6)
    scene = make_tabletop_scene(252)
    arrs = scene_arrays(scene)
    tail = arrs + (arrs[1].shape[0], arrs[3].shape[0])
    for _ in range(20):
        a = rng.uniform(m.lower, m.upper)
        path = np.clip(a + np.cumsum(rng.normal(scale=0.2, size=(6, 7)), axis=0), m.lower, m.upper)
        stopped = path_clearance(path, 0.01, *arm_arrays(), *tail, 0.0)
        assert (stopped < 0) == (every_substep_clearance(path, scene) < 0)


def wrist_paths(rng, n):
    """Short joint paths near link 5 / wrist contact (q6, q7 swept across the fold, the rest still)."""
    m = panda()
    out = []
    for _ in range(n):
        a = rng.uniform(m.lower, m.upper)
        a[5], a[6] = rng.uniform(0.5, 1.2), rng.uniform(m.lower[6], m.upper[6])
        b = a.copy()
        b[5] = max(a[5] - rng.uniform(0.1, 0.8), m.lower[5])
        b[6] = np.clip(a[6] + rng.normal(scale=0.5), m.lower[6], m.upper[6])
        out.append(np.stack([a, b]))
    return out


def test_the_dense_checks_follow_the_wrist_term():
    # paths that fold the wrist onto link 5: the pruned dense check is the minimum over every sub-step
    # (the wrist term pruned by its Lipschitz bound), and a segment the continuous check calls free
    # is free at a dense sampling; the wrist term is the minimum on many, some collide, some are free
    rng = np.random.default_rng(7)
    arrs = scene_arrays(empty_scene())
    full = arm_arrays() + arrs + (arrs[1].shape[0], arrs[3].shape[0])
    hits, n_free, wrist_min = 0, 0, 0
    for path in wrist_paths(rng, 40):
        ours = float(arm_clearance(path, empty_scene()))
        assert abs(ours - every_substep_clearance(path, empty_scene())) < 1e-12
        ends = configuration_clearance(path, empty_scene())
        hits += bool(ours < 0)
        wrist_min += bool(wrist_clearance(path).min() == ends.min())
        if segment_free(path[0], path[1], 0.0, 1e-4, *full):
            n_free += 1
            assert arm_clearance(path, empty_scene(), spacing=0.002) >= 0
    assert hits >= 5 and n_free >= 5 and wrist_min >= 10
