"""Equivariance of the world field v = VelocityField(frame, network) on untrained networks.

Paper Eq. field-equivariance: v(T x, t, T P) = R v(x, t, P). Each claim has its negative
control, and every check goes through the one helper ``equivariance_error``.
"""
import functools
import math

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from lit_symplan.frames import FrameAveraging, QueryConditioned, Reduced, Translation, World
from lit_symplan.frames.equivariance import axial_fraction, equivariance_error, motion_with_roll, random_task
from lit_symplan.geometry.se3 import random_rigid_motion
from lit_symplan.models import VelocityField, tiny_network

BROKEN = 1e-3            # a negative control must be at least this far from equivariant


def tiny_tcn(frame, local_geometry=False):
    return tiny_network(frame, local_geometry)


def tiny_so2(frame, local_geometry=False):
    return tiny_network(frame, local_geometry, equivariant=True)


@functools.lru_cache(maxsize=None)
def _field(frame_key, make, dtype, local_geometry):
    frame = frame_key[0](k=frame_key[1]) if frame_key[0] is FrameAveraging else frame_key[0]()
    torch.manual_seed(0)
    return VelocityField(frame, make(frame, local_geometry)).to(dtype)


def field(frame, make=tiny_tcn, dtype=torch.float64, local_geometry=False):
    """Untrained tiny fields, built once per configuration (they are only read)."""
    key = (type(frame), getattr(frame, "k", None))
    return _field(key, make, dtype, local_geometry)


def task_and_motion(seed, dtype, translation_only=False):
    g = torch.Generator().manual_seed(seed)
    task = random_task(g, batch=2, dtype=dtype)
    Q, tau = random_rigid_motion(g, (2,), dtype=dtype)
    if translation_only:
        Q = torch.eye(3, dtype=dtype).expand(2, 3, 3)
    return task, Q, tau


CASES = [  # frame, network, translation-equivariant, SE(3)-equivariant
    (World, tiny_tcn, False, False),
    (QueryConditioned, tiny_tcn, False, False),
    (Translation, tiny_tcn, True, False),
    (Reduced, tiny_tcn, True, False),
    (Reduced, "so2", True, True),
]


def _make(make):
    return tiny_so2 if make == "so2" else make


@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
@pytest.mark.parametrize("local_geometry", [False, True])
@pytest.mark.parametrize("frame_cls,make,trans_eq,rot_eq", CASES)
@given(seed=st.integers(0, 2**31 - 1))
def test_translation(frame_cls, make, trans_eq, rot_eq, local_geometry, dtype, seed, tol):
    f = field(frame_cls(), _make(make), dtype, local_geometry)
    task, Q, tau = task_and_motion(seed, dtype, translation_only=True)
    err = equivariance_error(f, task, Q, tau)
    assert (err < tol[dtype]) if trans_eq else (err > BROKEN), err


@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
@pytest.mark.parametrize("local_geometry", [False, True])
@pytest.mark.parametrize("frame_cls,make,trans_eq,rot_eq", CASES)
@given(seed=st.integers(0, 2**31 - 1))
def test_rigid_motion(frame_cls, make, trans_eq, rot_eq, local_geometry, dtype, seed, tol):
    f = field(frame_cls(), _make(make), dtype, local_geometry)
    task, Q, tau = task_and_motion(seed, dtype)
    err = equivariance_error(f, task, Q, tau)
    assert (err < tol[dtype]) if rot_eq else (err > BROKEN), err


@pytest.mark.parametrize("make", [tiny_tcn, "so2"])
def test_the_fields_checked_are_not_trivially_equivariant(make):
    """A zero field, or one along the start-goal axis only (the SO(2) head's rotating output
    zeroed), is equivariant by construction: the fields above have a real rotating part."""
    f = field(Reduced(), _make(make))
    task, _, _ = task_and_motion(0, torch.float64)
    assert axial_fraction(f, task) < 0.9
    zero = lambda x, t, scene, s, g: torch.zeros_like(x)   # noqa: E731
    assert equivariance_error(zero, task, *task_and_motion(0, torch.float64)[1:]) == math.inf


@pytest.mark.parametrize("k", [1, 3, 8])
@settings(max_examples=8)
@given(seed=st.integers(0, 2**31 - 1), j=st.integers(0, 31))
def test_frame_averaging_at_its_rolls(k, seed, j, tol):
    """A f is C_K-equivariant: SE(3)-equivariant for every T whose residual roll is 2 pi j / K."""
    f = field(FrameAveraging(Reduced(), k=k))
    task, Q0, tau0 = task_and_motion(seed, torch.float64)
    theta = torch.full((2,), 2 * math.pi * (j % k) / k, dtype=torch.float64)
    Q, tau = motion_with_roll(task["start"], task["goal"], Q0, tau0, theta)
    assert equivariance_error(f, task, Q, tau) < tol[torch.float64]


@given(seed=st.integers(0, 2**31 - 1))
def test_frame_averaging_off_its_rolls_is_not_equivariant(seed):
    """Negative control: half-way between two of the K rolls, A f is not equivariant."""
    k = 4
    f = field(FrameAveraging(Reduced(), k=k))
    task, Q0, tau0 = task_and_motion(seed, torch.float64)
    theta = torch.full((2,), math.pi / k, dtype=torch.float64)
    Q, tau = motion_with_roll(task["start"], task["goal"], Q0, tau0, theta)
    assert equivariance_error(f, task, Q, tau) > BROKEN


@given(seed=st.integers(0, 2**31 - 1))
def test_motion_with_roll_is_the_roll_it_names(seed):
    """The helper itself: Phi_{TP} o T = R_1(theta) o Phi_P on random points."""
    from lit_symplan.geometry import query_frame, roll
    from lit_symplan.geometry.se3 import apply_points
    task, Q0, tau0 = task_and_motion(seed, torch.float64)
    theta = torch.tensor([0.3, -2.0], dtype=torch.float64)
    Q, tau = motion_with_roll(task["start"], task["goal"], Q0, tau0, theta)
    R, m, _ = query_frame(task["start"], task["goal"])
    R2, m2, _ = query_frame(apply_points(Q, tau, task["start"]), apply_points(Q, tau, task["goal"]))
    p = task["x"]
    lhs = torch.einsum("bij,bnj->bni", R2, apply_points(Q, tau, p) - m2[:, None])
    rhs = torch.einsum("bij,bnj->bni", roll(theta) @ R, p - m[:, None])
    assert (lhs - rhs).abs().max() < 1e-12
