"""r = ||f - Af|| / ||Af|| against an independently computed planted field, in float64.

The planted field is f = e + w: e is SE(3)-equivariant by construction (built from differences
of points), w is a fixed world-frame vector per waypoint (no symmetry at all). Rolls by
2 pi k / K (K >= 2) about the query's axis u average any fixed vector to its axial part, so

    Af = e + (w . u) u,    f - Af = w - (w . u) u                       (per query, per waypoint)

and r follows in closed form, with no call into ``eval.residual``'s averaging. A residual
whose denominator were ||f|| instead of ||Af|| misses this value (kept as a negative control).
"""
import pytest
import torch

from lit_symplan.eval.residual import motions, residual
from lit_symplan.frames.equivariance import random_task

W = torch.randn(64, 3, generator=torch.Generator().manual_seed(5), dtype=torch.float64)


def _equivariant(x, t, scene, s, g):
    m = scene.sphere_mask.to(x.dtype)[..., None]
    c = (scene.sphere_centers * m).sum(1) / m.sum(1)
    return (g[:, None] - x) * (1 - t)[:, None, None] + 0.3 * (c[:, None] - x) * t[:, None, None]


def _planted(x, t, scene, s, g):
    return _equivariant(x, t, scene, s, g) + W[None]


def _interior_norm(v):
    return float(v[:, 1:-1].norm())


@pytest.mark.parametrize("seed,K", [(0, 2), (1, 9), (2, 32)])
def test_so2_residual_equals_closed_form(seed, K):
    task = random_task(torch.Generator().manual_seed(seed), batch=4)
    e = _equivariant(task["x"], task["t"], task["scene"], task["start"], task["goal"])
    u = task["goal"] - task["start"]
    u = u / u.norm(dim=-1, keepdim=True)                                   # (B, 3)
    axial = torch.einsum("nd,bd->bn", W, u)[..., None] * u[:, None, :]     # (B, 64, 3)
    Af, diff = e + axial, W[None] - axial
    want = _interior_norm(diff) / _interior_norm(Af)
    got = residual(_planted, task, K=K, action="so2")
    assert got["r"] == pytest.approx(want, rel=1e-9)
    assert got["norm_Af"] == pytest.approx(_interior_norm(Af), rel=1e-9)
    # the breakage's value differs by far more than the tolerance: ||f|| is not ||Af||
    wrong = _interior_norm(diff) / _interior_norm(e + W[None])
    assert abs(wrong - want) > 1e-3 * want


@pytest.mark.parametrize("seed,K", [(0, 9), (3, 32)])
def test_se3_residual_equals_closed_form_on_the_same_draws(seed, K):
    """Under K drawn motions the fixed part averages to mean_k Q_k^T w; e is untouched."""
    task = random_task(torch.Generator().manual_seed(seed), batch=3)
    e = _equivariant(task["x"], task["t"], task["scene"], task["start"], task["goal"])
    moves = motions("se3", task["start"], task["goal"], K, torch.Generator().manual_seed(11))
    mean_w = torch.stack([torch.einsum("bji,nj->bni", Q, W) for Q, _ in moves]).mean(0)
    want = _interior_norm(W[None] - mean_w) / _interior_norm(e + mean_w)
    got = residual(_planted, task, K=K, action="se3", generator=torch.Generator().manual_seed(11))
    assert got["r"] == pytest.approx(want, rel=1e-9)


def test_negative_control_norm_f_denominator_is_caught():
    """Rebuild r with the wrong denominator ||f|| from the function's own outputs: it must
    disagree with the closed form, so the test above would fail on that implementation."""
    task = random_task(torch.Generator().manual_seed(0), batch=4)
    got = residual(_planted, task, K=9, action="so2")
    broken_r = got["r"] * got["norm_Af"] / got["norm_f"]
    e = _equivariant(task["x"], task["t"], task["scene"], task["start"], task["goal"])
    u = task["goal"] - task["start"]
    u = u / u.norm(dim=-1, keepdim=True)
    axial = torch.einsum("nd,bd->bn", W, u)[..., None] * u[:, None, :]
    want = _interior_norm(W[None] - axial) / _interior_norm(e + axial)
    assert broken_r != pytest.approx(want, rel=1e-3)
