import numpy as np
import pytest
from helpers import blocked_problems, reference_clearance

from lit_symplan.planners import CHOMP
from lit_symplan.planners.chomp import smoothness_metric_inverse
from lit_symplan.planners.common import straight_line
from lit_symplan.planners.expert import default_refiner


@pytest.fixture(scope="module")
def hard():
    return blocked_problems(3)


def test_metric_inverse_closed_form():
    n = 62
    A = 2 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1)
    assert np.allclose(smoothness_metric_inverse(n) @ A, np.eye(n), atol=1e-10)


def test_chomp_lowers_its_objective(hard):
    c = CHOMP(iters=100, stop_when_free=False, check_every=0)
    for scene, p in hard:
        X0 = straight_line(p.start, p.goal)
        r = c.optimize(X0, scene, track=True)
        assert r.objective.shape == (101,)
        assert np.isclose(r.objective[0], c.objective(X0, scene))
        assert np.isclose(r.objective[-1], c.objective(r.path, scene))
        assert r.objective[-1] < 0.5 * r.objective[0]
        # the early steps all descend; near the optimum the non-conservative projected gradient
        # only jitters, by far less than the gain
        assert np.all(np.diff(r.objective[:15]) < 0)
        assert np.max(np.diff(r.objective)) < 0.01 * r.objective[0]


def test_chomp_leaves_the_straight_line_alone_without_obstacles(hard):
    """Negative control: far from every obstacle the straight line is CHOMP's fixed point, and a
    bent free path is only smoothed (it moves towards the line)."""
    from lit_symplan.geometry import Scene
    empty = Scene(np.array([[5.0, 5, 5]]), np.array([0.1]), np.zeros((0, 3)), np.zeros((0, 3)),
                  np.zeros((0, 3, 3)))
    _, p = hard[0]
    X0 = straight_line(p.start, p.goal)
    r = CHOMP(iters=50, stop_when_free=False, check_every=0).optimize(X0, empty)
    assert np.allclose(r.path, X0, atol=1e-12)
    bent = X0 + 0.1 * np.sin(np.linspace(0, np.pi, 64))[:, None] * np.array([0, 0, 1.0])
    r = CHOMP(iters=50, stop_when_free=False, check_every=0).optimize(bent, empty)
    assert np.abs(r.path - X0).max() < np.abs(bent - X0).max()


def test_chomp_endpoints_fixed_and_free_when_it_says_so(hard):
    c = CHOMP()
    for scene, p in hard:
        r = c.optimize(straight_line(p.start, p.goal), scene)
        assert np.array_equal(r.path[0], p.start) and np.array_equal(r.path[-1], p.goal)
        assert r.free == (reference_clearance(r.path, scene) >= 0)


def test_refiner_raises_clearance_of_a_free_path(hard):
    from lit_symplan.planners import RRTConnect, resample_uniform, shortcut
    scene, p = hard[0]
    X, _ = RRTConnect().solve_polyline(scene, p.start, p.goal, np.random.default_rng(0))
    P = resample_uniform(shortcut(X, scene, np.random.default_rng(0)), 64, keep_vertices=True)
    r = default_refiner().refine(P, scene)
    assert r.free and reference_clearance(r.path, scene) > reference_clearance(P, scene)


@pytest.mark.parametrize("kw", [dict(eta=0), dict(iters=-1), dict(lam=-1), dict(eps=0)])
def test_bad_hyperparameters(kw):
    with pytest.raises(ValueError):
        CHOMP(**kw)


def test_obstacle_culling_is_exact(hard):
    """Culling far obstacles changes nothing: same iterates as the unculled run."""
    for scene, p in hard:
        X0 = straight_line(p.start, p.goal)
        a = CHOMP(iters=80, stop_when_free=False, cull_every=5).optimize(X0, scene, track=True)
        b = CHOMP(iters=80, stop_when_free=False, cull_every=0).optimize(X0, scene, track=True)
        assert np.array_equal(a.path, b.path) and np.allclose(a.objective, b.objective)
