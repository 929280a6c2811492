"""The per-waypoint query probe (DilatedTCN(line_offset=True)): each waypoint's offset from the
straight line between the pinned endpoints, as an input feature."""
import torch
from test_obstacle_attention import call, field

from lit_symplan.frames import Reduced, World, random_task
from lit_symplan.frames.equivariance import transform_task
from lit_symplan.geometry.se3 import random_rigid_motion
from lit_symplan.models import DilatedTCN, PointNetEncoder, VelocityField


def test_line_offset_is_the_deviation_from_the_pinned_line_and_keeps_the_frame():
    """The per-waypoint query probe: zero on the straight line itself, x - line elsewhere; the
    reduced field with it still ignores a translation of the task (world frame: negative control),
    and it changes the field (the input is read)."""
    from lit_symplan.models.tcn import line_offsets
    from lit_symplan.objectives import straight_line
    task = random_task(torch.Generator().manual_seed(5))
    line = straight_line(task["start"], task["goal"])
    assert torch.allclose(line_offsets(line), torch.zeros_like(line), atol=1e-12)
    assert torch.allclose(line_offsets(task["x"]), task["x"] - line, atol=1e-12)

    def probe(frame):
        torch.manual_seed(0)
        net = DilatedTCN(channels=16, n_blocks=2, dilations=(1, 2), cond_dim=frame.cond_dim, time_dim=16,
                         encoder=PointNetEncoder(16, 16, 2), line_offset=True)
        return VelocityField(frame, net.double())
    g = torch.Generator().manual_seed(6)
    _, tau = random_rigid_motion(g, (2,))
    moved = transform_task(task, torch.eye(3, dtype=torch.float64).expand(2, 3, 3), tau)
    red, wor = probe(Reduced()), probe(World())
    assert torch.allclose(call(red, moved), call(red, task), atol=1e-9)
    assert (call(wor, moved) - call(wor, task)).abs().max() > 1e-6          # negative control
    plain = field(Reduced(), attention=False)
    assert red.network.inp.in_channels == plain.network.inp.in_channels + 3
