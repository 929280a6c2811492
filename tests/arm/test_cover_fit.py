"""The cover's fit: refined centres reach less beyond the hull, the cells cover, and every link's
spheres clear an obstacle only where its mesh does (pybullet, link by link)."""
import pytest

pytest.importorskip("pytorch_kinematics")
pytest.importorskip("pybullet")

import numpy as np  # noqa: E402

from lit_symplan.benchmark.tabletop import make_tabletop_scene  # noqa: E402
from lit_symplan.geometry.compiled import scene_arrays, sdf_points  # noqa: E402
from lit_symplan.geometry.mesh_judge import PandaMeshJudge  # noqa: E402
from lit_symplan.geometry.panda import panda  # noqa: E402
from lit_symplan.geometry.panda_spheres import (  # noqa: E402
    _cells,
    _excess,
    _face_samples,
    _hull_samples,
    fit_spheres,
    link_collision_points,
    panda_spheres,
    shortfall,
)


def test_cells_cover_every_point_with_no_larger_radius_than_the_nearest_centre():
    rng = np.random.default_rng(0)
    P, C = rng.normal(size=(500, 3)), rng.normal(size=(6, 3))
    d = np.linalg.norm(P[:, None] - C[None], axis=2)
    lab, r = _cells(d)
    assert np.all(d[np.arange(len(P)), lab] <= r[lab])
    near = np.argmin(d, axis=1)
    r_near = np.array([d[near == j, j].max(initial=0.0) for j in range(len(C))])
    assert np.all(r <= r_near) and r.sum() < r_near.sum()        # some cell let go of a far point


def test_refined_centres_reach_less_beyond_the_hull_than_kmeans():
    # link 5 (6 spheres), judged on a fresh face sample: the refined cover covers it and its mean
    # reach past the hull along the normals is well under the k-means cover's (no refinement)
    V = link_collision_points()["panda_link5"]
    Y, N, _ = _face_samples(V, 2000, np.random.default_rng(97))
    fresh = _hull_samples(V, 4000, np.random.default_rng(96))
    ex = {}
    for iters in (0, 100):
        C, r = fit_spheres(V, 6, iters=iters)
        assert shortfall(np.concatenate([Y, fresh]), C, r) <= 0
        ex[iters] = _excess(Y, N, C, r)[0].mean()
    assert ex[100] < 0.6 * ex[0]


def test_no_link_clears_an_obstacle_its_mesh_touches():
    # 300 configurations in 3 held-out scenes: wherever a link's spheres clear every obstacle,
    # pybullet finds no contact of that link's mesh with one (stronger than the verdict: no
    # link's miss is hidden by another's hit); some links do touch (the test is not vacuous)
    S, m = panda_spheres(), panda()
    mv = np.flatnonzero(S.moving)
    names = [m.frame_names[f] for f in S.frame[mv]]
    rng = np.random.default_rng(11)
    touched = 0
    for env in (250, 261, 287):
        scene = make_tabletop_scene(env)
        q = rng.uniform(m.lower, m.upper, size=(100, 7))
        T = m.fk(q)[:, S.frame[mv]]
        W = np.einsum("nsij,sj->nsi", T[..., :3, :3], S.centre[mv]) + T[..., :3, 3]
        clr = sdf_points(np.ascontiguousarray(W.reshape(-1, 3)), *scene_arrays(scene)[:5]).reshape(len(q), -1)
        clr -= S.radius[mv]
        with PandaMeshJudge(scene) as J:
            link = {J.p.getJointInfo(J.robot, j, physicsClientId=J.cid)[12].decode(): j
                    for j in range(J.p.getNumJoints(J.robot, physicsClientId=J.cid))}
            for i, x in enumerate(q):
                J.collides(x)                                        # sets the configuration
                hit = {c[3] for ob in J.obstacles
                       for c in J.p.getClosestPoints(J.robot, ob, 0.0, physicsClientId=J.cid) if c[8] < 0}
                for L in set(names):
                    clear = clr[i, [k for k, n in enumerate(names) if n == L]].min() >= 0
                    assert not (clear and link[L] in hit), (env, i, L)
                touched += bool(hit)
    assert touched > 50
