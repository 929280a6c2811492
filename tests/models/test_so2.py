"""The SO(2) backbone: v(R_1 x, R_1 O) = R_1 v(x, O) for any theta; a plain trunk does not."""
import functools
import math

import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from lit_symplan.frames import Conditioning, Reduced
from lit_symplan.frames.equivariance import equivariance_error, random_task
from lit_symplan.geometry import roll
from lit_symplan.models import (
    ComplexConv1d,
    ComplexLinear,
    PointNetEncoder,
    SO2EquivariantTCN,
    SO2PointNetEncoder,
    tiny_network,
)


@functools.lru_cache(maxsize=None)
def tiny(kind, local_geometry, dtype):
    torch.manual_seed(0)
    return tiny_network(Reduced(), local_geometry, equivariant=kind == "so2").to(dtype)


def as_field(net, l):
    """The network seen as a field on frame inputs; the (fixed) l is its only conditioning."""
    return lambda x, t, scene, s, g: net(x, t, scene, Conditioning(l))


@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
@pytest.mark.parametrize("local_geometry", [False, True])
@pytest.mark.parametrize("kind,equivariant", [("so2", True), ("plain", False)])
@given(seed=st.integers(0, 2**31 - 1), theta=st.floats(0.05, 2 * math.pi - 0.05))
def test_roll_equivariance(kind, equivariant, local_geometry, dtype, seed, theta, tol):
    net = tiny(kind, local_geometry, dtype)
    task = random_task(torch.Generator().manual_seed(seed), batch=2, dtype=dtype)
    Q = roll(torch.full((2,), theta, dtype=dtype))
    err = equivariance_error(as_field(net, torch.rand(2, 1, dtype=dtype)), task, Q,
                             torch.zeros(2, 3, dtype=dtype))
    assert (err < tol[dtype]) if equivariant else (err > 1e-3), err


@given(seed=st.integers(0, 2**31 - 1), theta=st.floats(0, 2 * math.pi))
def test_so2_encoder_code_is_invariant_and_rot_code_rotates(seed, theta):
    torch.manual_seed(0)
    enc = SO2PointNetEncoder(16, 16, 2).double()
    task = random_task(torch.Generator().manual_seed(seed), batch=2)
    from lit_symplan.geometry import transform_scene
    Q = roll(torch.full((2,), theta, dtype=torch.float64))
    code, zr = enc(task["scene"])
    code_r, zr_r = enc(transform_scene(task["scene"], Q, torch.zeros(2, 3, dtype=torch.float64)))
    c, s = math.cos(theta), math.sin(theta)
    rotated = torch.stack([c * zr[:, 0] - s * zr[:, 1], s * zr[:, 0] + c * zr[:, 1]], 1)
    assert (code - code_r).abs().max() < 1e-10
    assert (zr_r - rotated).abs().max() < 1e-10
    assert (zr_r - zr).abs().max() > 1e-6 or abs(math.sin(theta / 2)) < 1e-3   # it does rotate


def test_complex_layers_match_complex_arithmetic():
    torch.manual_seed(0)
    conv = ComplexConv1d(3, 5, kernel_size=3, dilation=2).double()
    x = torch.randn(2, 2, 3, 11, dtype=torch.float64)
    W = torch.complex(conv.weight_re, conv.weight_im)
    z = torch.complex(x[:, 0], x[:, 1])
    ref = torch.nn.functional.conv1d(z, W, padding=2, dilation=2)
    out = conv(x)
    assert torch.allclose(out[:, 0], ref.real) and torch.allclose(out[:, 1], ref.imag)
    lin = ComplexLinear(3, 4).double()
    v = torch.randn(7, 2, 3, dtype=torch.float64)
    ref = torch.complex(v[:, 0], v[:, 1]) @ torch.complex(lin.weight_re, lin.weight_im).T
    o = lin(v)
    assert torch.allclose(o[:, 0], ref.real) and torch.allclose(o[:, 1], ref.imag)


def test_so2_rejects_bad_sizes():
    with pytest.raises(ValueError, match="divisible by 4"):
        SO2EquivariantTCN(channels=18)
    with pytest.raises(ValueError, match="SO2PointNetEncoder"):
        SO2EquivariantTCN(channels=16, encoder=PointNetEncoder())
