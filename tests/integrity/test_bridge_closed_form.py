"""The bridge prior's covariance is the Brownian bridge's, min(s, t) - s t, scaled (float64).

The Karhunen-Loeve series sum_k 2 sin(k pi s) sin(k pi t) / (k pi)^2 converges to min(s, t) - s t;
truncated at M modes the error is at most sum_{k > M} 2 / (k pi)^2 < 2 / (pi^2 M). The basis is
scaled so its largest marginal std is 1, so the comparison is against the kernel divided by its
largest value on the grid. A basis decaying as 1/(pi k)^2 gives another kernel entirely.
"""
import numpy as np
import pytest
import torch

from lit_symplan.objectives.prior import bridge_basis, prior_noise

N = 64


def _bridge_kernel(n=N):
    tau = np.linspace(0, 1, n)
    K = np.minimum.outer(tau, tau) - np.outer(tau, tau)
    return K / K.diagonal().max()


@pytest.mark.parametrize("modes", [500, 2000])
def test_basis_covariance_is_the_brownian_bridge(modes):
    B = bridge_basis(N, modes, dtype=torch.float64).numpy()
    C = B @ B.T
    assert C.diagonal().max() == pytest.approx(1.0, abs=1e-12)
    assert np.abs(C - _bridge_kernel()).max() < 4 * 2 / (np.pi ** 2 * modes) / 0.25 + 1e-9


def test_few_modes_are_the_leading_terms():
    """The first modes carry the series' own weights: column k ~ sin(k pi tau) / k."""
    B = bridge_basis(N, 4, dtype=torch.float64).numpy()
    tau = np.linspace(0, 1, N)
    scale = B[1, 0] / np.sin(np.pi * tau[1])
    for k in range(1, 5):
        ref = np.sin(k * np.pi * tau) / k
        assert np.allclose(B[:, k - 1], scale * ref, atol=1e-12)


def test_drawn_noise_has_that_covariance():
    """prior_noise draws from the basis: its sample covariance matches B B^T."""
    g = torch.Generator().manual_seed(0)
    eps = prior_noise(20_000, N, 32, dtype=torch.float64, generator=g).numpy()   # (S, N, 3)
    B = bridge_basis(N, 32, dtype=torch.float64).numpy()
    emp = np.einsum("snd,smd->nm", eps, eps) / (eps.shape[0] * 3)
    assert np.abs(emp - B @ B.T).max() < 0.03


def test_negative_control_squared_decay_is_far_from_the_kernel():
    k = np.arange(1, 2001)
    tau = np.linspace(0, 1, N)
    B = np.sqrt(2) * np.sin(np.pi * np.outer(tau, k)) / (np.pi * k) ** 2
    C = B @ B.T
    assert np.abs(C / C.diagonal().max() - _bridge_kernel()).max() > 0.05
