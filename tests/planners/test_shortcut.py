import numpy as np
import pytest
from helpers import blocked_problems, reference_clearance

from lit_symplan.planners import RRTConnect, shortcut
from lit_symplan.planners.common import SceneArrays


def _length(P):
    return float(np.linalg.norm(np.diff(P, axis=0), axis=1).sum())


@pytest.fixture(scope="module")
def rrt_paths():
    out = []
    rrt = RRTConnect()
    for scene, p in blocked_problems(3):
        X, _ = rrt.solve_polyline(SceneArrays(scene), p.start, p.goal, np.random.default_rng(3))
        assert X is not None
        out.append((scene, X))
    return out


def test_shortcut_keeps_endpoints_free_and_shorter(rrt_paths):
    for scene, X in rrt_paths:
        Y = shortcut(X, scene, np.random.default_rng(0), iters=64)
        assert np.array_equal(Y[0], X[0]) and np.array_equal(Y[-1], X[-1])
        assert _length(Y) <= _length(X) + 1e-12
        assert reference_clearance(Y, scene) >= 0


def test_shortcut_deterministic_given_rng(rrt_paths):
    scene, X = rrt_paths[0]
    a = shortcut(X, scene, np.random.default_rng(5))
    b = shortcut(X, scene, np.random.default_rng(5))
    assert np.array_equal(a, b)


def test_shortcut_removes_a_free_detour():
    """Negative control for 'never longer': a detour in empty space is cut to near-straight."""
    from lit_symplan.geometry import Scene
    empty = Scene(np.array([[5.0, 5, 5]]), np.array([0.1]), np.zeros((0, 3)), np.zeros((0, 3)),
                  np.zeros((0, 3, 3)))
    X = np.array([[-0.5, 0, 0], [-0.2, 0.6, 0], [0.1, -0.6, 0.2], [0.5, 0, 0]])
    Y = shortcut(X, empty, np.random.default_rng(0), iters=200)
    assert _length(Y) < 0.5 * _length(X)
    assert _length(Y) < 1.0 + 0.02


def test_shortcut_never_accepts_a_colliding_chord(rrt_paths):
    # with an absurd robot radius every chord collides: the path must come back unchanged
    scene, X = rrt_paths[0]
    Y = shortcut(X, scene, np.random.default_rng(0), iters=64, rho=5.0)
    assert np.array_equal(X, Y)


def test_shortcut_bad_input():
    with pytest.raises(ValueError, match="shape"):
        shortcut(np.zeros((1, 3)), None, np.random.default_rng(0))
