"""The smooth bridge prior (FlowMatching(prior_modes=K)): its law, its smoothness, its
rotation invariance (with a negative control), and that it reaches the sampler."""
import pytest
import torch

from lit_symplan.geometry.se3 import random_rotation
from lit_symplan.objectives import FlowMatching, straight_line
from lit_symplan.objectives.prior import bridge_basis, bridge_prior, gaussian_prior

N = 20000


def ends(B=N):
    s = torch.tensor([[-0.5, 0.1, 0.2]], dtype=torch.float64).expand(B, 3)
    g = torch.tensor([[0.6, -0.3, 0.0]], dtype=torch.float64).expand(B, 3)
    return s, g


def test_bridge_is_pinned_centred_and_peaks_at_prior_std_mid_path():
    s, g = ends()
    x0 = bridge_prior(s, g, 0.2, 8, generator=torch.Generator().manual_seed(0))
    assert torch.equal(x0[:, 0], s) and torch.equal(x0[:, -1], g)
    noise = x0 - straight_line(s, g)
    std = noise.std(0)                                                # (64, 3)
    assert noise.mean(0).abs().max() < 0.01
    assert abs(float(std.max()) - 0.2) < 0.01                        # the largest marginal std
    assert float(std[1].max()) < 0.05 and float(std[62].max()) < 0.05  # it tapers to the pins
    assert abs(float(std[31:33].mean()) - 0.2) < 0.01                # mid-path is the widest


def test_bridge_is_smooth_and_white_noise_is_not():
    """Mean |second difference| of the noise: the bridge's is an order of magnitude below the
    white prior's at the same std (the reason for the option)."""
    s, g = ends(2000)
    gen = torch.Generator().manual_seed(1)
    def rough(x):
        n = x - straight_line(s, g)
        return float((n[:, 2:] - 2 * n[:, 1:-1] + n[:, :-2]).abs().mean())
    smooth, white = rough(bridge_prior(s, g, 0.2, 8, generator=gen)), rough(gaussian_prior(s, g, 0.2,
                                                                                           generator=gen))
    assert smooth < white / 20, (smooth, white)


def test_bridge_spreads_the_slowest_shape_and_white_noise_barely_does():
    """Projection of the noise on the one-bump mode sin(pi tau): the bridge moves whole paths
    to either side of the line, white noise of the same std hardly at all."""
    s, g = ends(4000)
    gen = torch.Generator().manual_seed(2)
    bump = torch.sin(torch.pi * torch.linspace(0, 1, 64, dtype=torch.float64))
    bump = bump / bump.norm()
    def spread(x):
        return float(torch.einsum("n,bnd->bd", bump, x - straight_line(s, g)).std())
    assert spread(bridge_prior(s, g, 0.2, 8, generator=gen)) > 4 * spread(gaussian_prior(s, g, 0.2,
                                                                                         generator=gen))


def test_bridge_law_is_rotation_invariant_and_an_anisotropic_control_is_not():
    """Cov of R eps equals cov of eps for the bridge; a negative control (noise stretched along
    x) changes under the same rotation, so the check can fail."""
    s, g = ends()
    noise = bridge_prior(s, g, 0.2, 8, generator=torch.Generator().manual_seed(3)) - straight_line(s, g)
    R = random_rotation(torch.Generator().manual_seed(4), dtype=torch.float64)
    mid = noise[:, 32]                                               # (N, 3)
    cov, cov_R = torch.cov(mid.T), torch.cov((mid @ R.T).T)
    assert torch.allclose(cov, cov_R, atol=0.003)
    stretched = mid * torch.tensor([2.0, 1.0, 1.0], dtype=torch.float64)
    assert not torch.allclose(torch.cov(stretched.T), torch.cov((stretched @ R.T).T), atol=0.003)


def test_flow_matching_uses_the_bridge_and_rejects_bad_modes():
    s, g = ends(8)
    fm = FlowMatching(prior_modes=4)
    x0 = fm.prior(s, g, torch.Generator().manual_seed(0)) - straight_line(s, g)
    basis = bridge_basis(64, 4, torch.float64)                        # x0 lies in the 4-mode span
    proj = basis @ torch.linalg.pinv(basis)                           # (64, 64) projector on the span
    assert torch.allclose(torch.einsum("mn,bnd->bmd", proj, x0), x0, atol=1e-10)
    assert "prior_modes=4" in repr(fm) and "prior_modes" not in repr(FlowMatching())
    for bad in (0, -1, 2.5):
        with pytest.raises(ValueError, match="prior_modes"):
            FlowMatching(prior_modes=bad)


@pytest.mark.parametrize("eta", [0.0, 1.0])
def test_ddpm_with_the_bridge_is_smooth_end_to_end(eta):
    """DDPM(prior_modes=K): the forward noise and the ancestral noise are both bridge noise, so
    a zero field (predicting v = 0) keeps every iterate in the K-mode span; white DDPM does not."""
    from lit_symplan.objectives import DDPM
    s, g = ends(4)
    zero = lambda x, t, *a: torch.zeros_like(x)                    # noqa: E731
    basis = bridge_basis(64, 4, torch.float64)
    proj = basis @ torch.linalg.pinv(basis)
    def in_span(x):
        r = x - straight_line(s, g)
        return torch.allclose(torch.einsum("mn,bnd->bmd", proj, r), r, atol=1e-9)
    x = DDPM(steps=4, eta=eta, prior_modes=4).sample(zero, None, s, g,
                                                     generator=torch.Generator().manual_seed(0))
    assert in_span(x) and torch.equal(x[:, 0], s) and torch.equal(x[:, -1], g)
    assert not in_span(DDPM(steps=4, eta=eta).sample(zero, None, s, g,
                                                     generator=torch.Generator().manual_seed(0)))
