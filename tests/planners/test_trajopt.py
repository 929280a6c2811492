import numpy as np
import pytest
from helpers import blocked_problems
from hypothesis import given
from hypothesis import strategies as st

from lit_symplan.benchmark import make_scene
from lit_symplan.geometry import sdf
from lit_symplan.planners import TrajOpt
from lit_symplan.planners.common import SceneArrays, straight_line
from lit_symplan.planners.distance_kernel import primitive_distances
from lit_symplan.planners.trajopt import _samples


@pytest.fixture(scope="module")
def hard():
    return blocked_problems(2)


@given(seed=st.integers(0, 10_000))
def test_primitive_distances_match_scene_sdf_and_gradients(seed):
    scene = make_scene(250)
    P = np.random.default_rng(seed).uniform(-1, 1, (8, 3))
    D, G = primitive_distances(P, *SceneArrays(scene).full)
    assert np.allclose(D.min(1), sdf(P, scene), atol=1e-12)
    h = 1e-6
    for c in range(3):
        e = np.zeros(3)
        e[c] = h
        Dp, _ = primitive_distances(P + e, *SceneArrays(scene).full)
        Dm, _ = primitive_distances(P - e, *SceneArrays(scene).full)
        assert np.allclose((Dp - Dm) / (2 * h), G[..., c], atol=1e-4)


def _linear_violation(t, X0, X1, lin, smp):
    """max over active rows of d_safe - (d0 + n . (p(X1) - p(X0)))."""
    k, d0, g = lin
    a, b, w0, w1 = smp
    dp = w0[k, None] * (X1[a[k]] - X0[a[k]]) + w1[k, None] * (X1[b[k]] - X0[b[k]])
    return float(np.max(t.d_safe - (d0 + np.einsum("kc,kc->k", g, dp))))


def test_qp_solution_satisfies_its_linearised_constraints():
    """One sphere on the straight line: the linearised constraints are feasible, and the QP's
    solution (large mu) satisfies every one of them; the line itself violates them."""
    from lit_symplan.geometry import Scene
    scene = Scene(np.array([[0.0, 0.02, 0.0]]), np.array([0.15]), np.zeros((0, 3)), np.zeros((0, 3)),
                  np.zeros((0, 3, 3)))
    t = TrajOpt()
    arr = SceneArrays(scene)
    X0 = straight_line(np.array([-0.6, 0, 0]), np.array([0.6, 0, 0]))
    smp = _samples(64)
    lin = t.convexify(X0, arr, smp)
    assert _linear_violation(t, X0, X0, lin, smp) > 0.1             # negative control
    X1, model = t.solve_qp(X0, lin, smp, mu=1e4, trust=0.3)
    assert np.max(np.abs(X1 - X0)) <= 0.3 + 1e-6                    # trust region respected
    assert np.array_equal(X1[0], X0[0]) and np.array_equal(X1[-1], X0[-1])
    assert _linear_violation(t, X0, X1, lin, smp) < 1e-5            # linearised constraints hold
    assert model < t.merit(X0, arr, smp, 1e4)


def test_qp_model_is_the_hinge_of_its_linearisation(hard):
    """In cluttered scenes the linearisations can conflict; the model value returned must still be
    length + mu * sum of the linearised hinges, recomputed here independently."""
    t = TrajOpt()
    for scene, p in hard:
        arr = SceneArrays(scene)
        X0 = straight_line(p.start, p.goal)
        smp = _samples(64)
        lin = t.convexify(X0, arr, smp)
        X1, model = t.solve_qp(X0, lin, smp, mu=100.0, trust=0.1)
        k, d0, g = lin
        a, b, w0, w1 = smp
        dp = w0[k, None] * (X1[a[k]] - X0[a[k]]) + w1[k, None] * (X1[b[k]] - X0[b[k]])
        hinge = np.maximum(t.d_safe - (d0 + np.einsum("kc,kc->k", g, dp)), 0).sum()
        assert np.isclose(model, t.length_cost(X1) + 100.0 * hinge, rtol=1e-6)
        assert np.max(np.abs(X1 - X0)) <= 0.1 + 1e-6


def test_solved_trajopt_meets_its_exact_constraints(hard):
    t = TrajOpt()
    for scene, p in hard:                   # blocked straight lines: optimising is required
        r = t.plan(scene, p.start, p.goal, np.random.default_rng(0))
        assert r.success, r.reason
        d, _ = t._distances(r.path, SceneArrays(scene), _samples(64))
        assert d.min() >= t.d_safe - 1e-3


@pytest.mark.parametrize("kw", [dict(d_safe=0.1, d_check=0.05), dict(mu_factor=1.0), dict(trust0=0)])
def test_bad_hyperparameters(kw):
    with pytest.raises(ValueError):
        TrajOpt(**kw)
