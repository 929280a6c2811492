"""Shape statistics: exact on a straight line and on a known zig-zag, and they tell them apart."""
import numpy as np
import pytest

from lit_symplan.eval.shape import shape_stats


def line(n=64):
    s, g = np.zeros(3), np.array([2.0, 0.0, 0.0])
    tau = np.linspace(0, 1, n)[:, None]
    return s, g, (1 - tau) * s + tau * g


def test_straight_line_is_smooth_and_as_short_as_possible():
    s, g, x = line()
    st = shape_stats(x[None, None], s[None], g[None], np.array([[0.1]]))
    assert st["roughness"] == pytest.approx(0.0, abs=1e-15)
    assert st["length_ratio"] == pytest.approx(1.0)
    assert st["clearance"] == pytest.approx(0.1)


def test_zigzag_reads_its_amplitude_and_length():
    """+-a on y at alternate interior waypoints: |second difference| is 4a in y (2a next to the
    pinned ends), 0 in x and z; each of the 63 segments gets longer."""
    s, g, x = line()
    a = 0.01
    z = x.copy()
    z[1:-1:2, 1] += a
    z[2:-1:2, 1] -= a
    st = shape_stats(z[None, None], s[None], g[None], np.zeros((1, 1)))
    sec = np.abs(z[2:] - 2 * z[1:-1] + z[:-2])
    assert st["roughness"] == pytest.approx(sec.mean())
    assert st["roughness"] > 0.9 * 4 * a / 3                       # y carries it, averaged over 3 coordinates
    seg = np.linalg.norm(np.diff(z, axis=0), axis=1).sum() / 2.0
    assert st["length_ratio"] == pytest.approx(seg) and seg > 1.0


def test_bad_shape_is_an_error():
    with pytest.raises(ValueError, match="samples"):
        shape_stats(np.zeros((2, 64, 3)), np.zeros((2, 3)), np.ones((2, 3)), np.zeros((2, 1)))
