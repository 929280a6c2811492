"""The velocity field depends on the flow time t: an untrained network, two t values, two outputs.

A network whose time embedding is fed zeros still trains and samples (it learns the average
velocity over t), so nothing else in the suite notices it; this property does, and the
zeroed embedding is kept below as its negative control.
"""
import pytest
import torch

from lit_symplan.frames import Reduced, World
from lit_symplan.frames.equivariance import random_task
from lit_symplan.models import SinusoidalTimeEmbedding, VelocityField, tiny_network


def _t_gap(field, task) -> float:
    """max |v(x, t=0.1) - v(x, t=0.7)| / max |v(x, t=0.1)| over the interior waypoints."""
    x, scene, s, g = task["x"], task["scene"], task["start"], task["goal"]
    with torch.no_grad():
        v0 = field(x, torch.full_like(task["t"], 0.1), scene, s, g)[:, 1:-1]
        v1 = field(x, torch.full_like(task["t"], 0.7), scene, s, g)[:, 1:-1]
    return float((v0 - v1).abs().max() / v0.abs().max().clamp(min=1e-300))


FIELDS = [(World(), False), (Reduced(), False), (Reduced(), True)]


def _field(frame, equivariant):
    torch.manual_seed(0)
    return VelocityField(frame, tiny_network(frame, equivariant=equivariant)).double().eval()


@pytest.mark.parametrize("frame,equivariant", FIELDS)
def test_field_output_depends_on_t(frame, equivariant):
    task = random_task(torch.Generator().manual_seed(0), batch=3)
    assert _t_gap(_field(frame, equivariant), task) > 1e-3


@pytest.mark.parametrize("frame,equivariant", FIELDS)
def test_negative_control_zero_time_embedding_is_caught(frame, equivariant, monkeypatch):
    """The breakage itself: the embedding sees t = 0 whatever t is, and the gap closes."""
    forward = SinusoidalTimeEmbedding.forward
    monkeypatch.setattr(SinusoidalTimeEmbedding, "forward",
                        lambda self, t: forward(self, torch.zeros_like(t)))
    task = random_task(torch.Generator().manual_seed(0), batch=3)
    assert _t_gap(_field(frame, equivariant), task) < 1e-12
