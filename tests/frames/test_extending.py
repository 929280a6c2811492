"""The "a new frame" example of docs/usage.md, run as written: on both state spaces it is exactly
translation-equivariant and (the negative control) not rotation-equivariant."""
import pytest
import torch

from lit_symplan.frames import Conditioning, Frame
from lit_symplan.frames.equivariance import equivariance_error, random_task
from lit_symplan.geometry import Euclidean3, SE3Poses, transform_scene
from lit_symplan.geometry.se3 import random_rigid_motion
from lit_symplan.models import DilatedTCN, PointNetEncoder, VelocityField


class Centred(Frame):                       # recentre on the start only
    cond_dim = 3

    def points_to_frame(self, x, scene, start, goal):
        eye = torch.eye(3, dtype=start.dtype).expand(start.shape[0], 3, 3)
        x_f = None if x is None else x - start[:, None]
        return x_f, transform_scene(scene, eye, -start), Conditioning(goal - start)

    def vectors_from_frame(self, v_f, start, goal):
        return v_f


@pytest.mark.parametrize("space", [Euclidean3(), SE3Poses()], ids=lambda s: s.name)
def test_a_new_frame_acts_on_either_space(space, tol):
    torch.manual_seed(0)
    frame = Centred(space=space)
    net = DilatedTCN(channels=16, n_blocks=2, dilations=(1, 2), cond_dim=frame.cond_dim, time_dim=16,
                     encoder=PointNetEncoder(hidden=16, out_dim=16, n_layers=2),
                     state_features=space.feature_dim, velocity_dim=space.tangent_dim)
    field = VelocityField(frame, net).double()
    g = torch.Generator().manual_seed(1)
    task = random_task(g, space=space)
    Q, tau = random_rigid_motion(g, (2,), dtype=torch.float64)
    eye = torch.eye(3, dtype=torch.float64).expand(2, 3, 3)
    assert equivariance_error(field, task, eye, tau) < tol[torch.float64]
    assert equivariance_error(field, task, Q, tau) > 1e-3
