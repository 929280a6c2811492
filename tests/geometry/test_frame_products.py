"""The frame maps' matrix-vector product (``geometry.frames._mv``) takes a batched matmul where it
can; it must equal the einsum it replaces on every shape, errors included."""
from __future__ import annotations

import itertools

import torch

from lit_symplan.geometry.frames import _mv


def _einsum(R, v):
    return torch.einsum("...ij,...j->...i", R, v)


def _outcome(fn, R, v):
    try:
        return fn(R, v)
    except RuntimeError:
        return None


def test_mv_equals_the_einsum_on_every_broadcast_shape():
    torch.manual_seed(0)
    sizes, checked = (1, 2, 3), 0
    for r_rank, v_rank in itertools.product(range(4), range(4)):
        for rb in itertools.product(sizes, repeat=r_rank):
            for vb in itertools.product(sizes + (0,), repeat=v_rank):
                R = torch.randn(*rb, 3, 3, dtype=torch.float64)
                v = torch.randn(*vb, 3, dtype=torch.float64)
                want, got = _outcome(_einsum, R, v), _outcome(_mv, R, v)
                assert (want is None) == (got is None), (rb, vb)
                if want is not None:
                    assert got.shape == want.shape, (rb, vb)
                    torch.testing.assert_close(got, want, rtol=1e-13, atol=1e-13)
                    checked += 1
    assert checked > 1000


def test_mv_rotates_each_vector_by_its_own_batch_entry():
    """Negative control against a wrong broadcast: (B, 1, 3, 3) on (B, N, 3) uses R[b] for row b."""
    R = torch.stack([torch.eye(3), -torch.eye(3)])[:, None]               # (2, 1, 3, 3)
    v = torch.ones(2, 4, 3)
    out = _mv(R, v)
    assert torch.equal(out[0], v[0]) and torch.equal(out[1], -v[1])
