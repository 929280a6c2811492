"""The state spaces as manifolds with a group action: exp/log inverse, geodesics, the action on
states and velocities, with negative controls."""
import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from lit_symplan.frames.equivariance import random_task, transform_task
from lit_symplan.geometry import Euclidean3, SE3Poses
from lit_symplan.geometry.se3 import random_rigid_motion
from lit_symplan.geometry.so3 import quat_angle
from lit_symplan.geometry.spaces import turn

SPACES = [Euclidean3(), SE3Poses()]
seeds = st.integers(0, 2**31 - 1)


def close(space, x, y, atol):
    """States equal: positions to atol, orientations up to q ~ -q."""
    if not torch.allclose(x[..., :3], y[..., :3], atol=atol):
        return False
    return space.dim == 3 or bool(quat_angle(x[..., 3:], y[..., 3:]).max() < 1e-6)


@pytest.mark.parametrize("space", SPACES, ids=lambda s: s.name)
@given(seed=seeds)
def test_expmap_inverts_logmap_and_geodesic_is_pinned(space, seed):
    task = random_task(torch.Generator().manual_seed(seed), space=space)
    x, y = task["x"][:, :32], task["x"][:, 32:]
    assert close(space, space.expmap(x, space.logmap(x, y)), y, 1e-9)
    geo = space.geodesic(task["start"], task["goal"], 64)
    assert torch.equal(geo[:, 0], task["start"]) and torch.equal(geo[:, -1], task["goal"])
    # the geodesic's finite difference is logmap(start, goal) (constant speed), not zero (control)
    h = 1 / 63
    u = space.logmap(geo[:, 30], geo[:, 31]) / h
    assert torch.allclose(u, space.logmap(task["start"], task["goal"]), atol=1e-6)
    assert u.abs().max() > 1e-3


@pytest.mark.parametrize("space", SPACES, ids=lambda s: s.name)
@given(seed=seeds)
def test_action_commutes_with_the_manifold_maps(space, seed):
    """T exp_x(u) = exp_{T x}(Q u): a motion maps geodesics to geodesics and turns velocities."""
    g = torch.Generator().manual_seed(seed)
    task = random_task(g, space=space)
    Q, tau = random_rigid_motion(g, (2,), dtype=torch.float64)
    x, y = task["x"][:, :32], task["x"][:, 32:]
    u = space.logmap(x, y)
    Tx = space.act(Q, tau, x)
    assert close(space, space.act(Q, tau, space.expmap(x, u)), space.expmap(Tx, turn(Q, u)), 1e-9)
    assert close(space, transform_task(task, Q, tau, space)["x"][:, :32], Tx, 1e-12)
    # negative control: the velocity not turned by Q lands elsewhere
    assert not close(space, space.act(Q, tau, space.expmap(x, u)), space.expmap(Tx, u), 1e-6)


def test_poses_stay_unit_and_bad_input_is_named():
    space = SE3Poses()
    x = random_task(torch.Generator().manual_seed(0), space=space)["x"]
    big = space.expmap(x, 40 * torch.ones(*x.shape[:-1], 6, dtype=x.dtype))
    assert (big[..., 3:].norm(dim=-1) - 1).abs().max() < 1e-12
    with pytest.raises(ValueError, match="non-unit quaternions"):
        space.check("start", torch.tensor([0.0, 0, 0, 2, 0, 0, 0]))
    with pytest.raises(ValueError, match="outside the workspace"):
        Euclidean3().check("goal", torch.tensor([3.0, 0, 0]))
