import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from lit_symplan.planners import resample_uniform

polylines = arrays(np.float64, st.tuples(st.integers(2, 10), st.just(3)),
                   elements=st.floats(-1, 1, allow_nan=False)).filter(
    lambda P: np.linalg.norm(np.diff(P, axis=0), axis=1).min() > 1e-3)


def _arc(P):
    return np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])


def _on_polyline(q, P, tol=1e-9):
    a, b = P[:-1], P[1:]
    ab = b - a
    t = np.clip(np.einsum("kc,kc->k", q - a, ab) / np.einsum("kc,kc->k", ab, ab), 0, 1)
    return np.min(np.linalg.norm(a + t[:, None] * ab - q, axis=1)) < tol


@given(P=polylines)
def test_uniform_endpoints_and_equal_arclength(P):
    out = resample_uniform(P, 64)
    assert out.shape == (64, 3) and out.dtype == np.float64
    assert np.array_equal(out[0], P[0]) and np.array_equal(out[-1], P[-1])
    assert all(_on_polyline(q, P) for q in out)
    # the samples sit at s_j = j L / 63 of the input polyline's arc length
    L = _arc(P)[-1]
    s = np.linspace(0, L, 64)
    for k in (1, 20, 40, 62):
        i = np.searchsorted(_arc(P), s[k], side="right") - 1
        i = min(i, len(P) - 2)
        t = (s[k] - _arc(P)[i]) / (_arc(P)[i + 1] - _arc(P)[i])
        assert np.allclose(out[k], P[i] + t * (P[i + 1] - P[i]), atol=1e-9)


@given(P=polylines)
def test_keep_vertices_traces_the_same_polyline(P):
    out = resample_uniform(P, 64, keep_vertices=True)
    assert out.shape == (64, 3)
    assert np.array_equal(out[0], P[0]) and np.array_equal(out[-1], P[-1])
    for v in P:                                          # every vertex is kept
        assert np.min(np.linalg.norm(out - v, axis=1)) < 1e-12
    assert all(_on_polyline(q, P) for q in out)
    assert np.isclose(_arc(out)[-1], _arc(P)[-1])        # same length: no corner is cut


def test_uniform_cuts_corners_negative_control():
    """Plain arc-length resampling drops a corner that does not fall on a sample."""
    P = np.array([[0, 0, 0], [0.5037, 0, 0], [0.5037, 0.5, 0]], float)
    out = resample_uniform(P, 64)
    assert np.min(np.linalg.norm(out - P[1], axis=1)) > 1e-4
    assert _arc(out)[-1] < _arc(P)[-1] - 1e-6


def test_bad_input():
    with pytest.raises(ValueError, match="shape"):
        resample_uniform(np.zeros((1, 3)))
    with pytest.raises(ValueError, match="n must be"):
        resample_uniform(np.zeros((2, 3)), n=1)
    with pytest.raises(ValueError, match="non-finite"):
        resample_uniform(np.array([[0, 0, 0], [np.nan, 0, 0]]))
    with pytest.raises(ValueError, match="at most"):
        resample_uniform(np.random.rand(70, 3), 64, keep_vertices=True)


def test_zero_length_path():
    out = resample_uniform(np.array([[0.1, 0.2, 0.3]] * 2), 64)
    assert out.shape == (64, 3) and np.all(out == [0.1, 0.2, 0.3])
