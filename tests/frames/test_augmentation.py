"""Augmentations move the whole problem rigidly: feasibility and the reduced task are preserved."""
import math

import torch
from hypothesis import given
from hypothesis import strategies as st

from lit_symplan.frames import RollAugmentation, SE3Augmentation
from lit_symplan.frames.equivariance import random_task
from lit_symplan.geometry import query_frame, sdf, to_frame_points


def batch(seed):
    task = random_task(torch.Generator().manual_seed(seed), batch=3)
    return {"paths": task["x"], "start": task["start"], "goal": task["goal"], "scene": task["scene"],
            "env_index": torch.arange(3)}


@given(seed=st.integers(0, 2**31 - 1))
def test_se3_moves_everything_consistently(seed):
    b = batch(seed)
    out = SE3Augmentation(translation_scale=0.5)(b, torch.Generator().manual_seed(seed))
    assert torch.allclose(sdf(out["paths"], out["scene"]), sdf(b["paths"], b["scene"]), atol=1e-10)
    assert torch.equal(out["paths"][:, 0], out["start"]) and torch.equal(out["paths"][:, -1], out["goal"])
    assert torch.equal(out["env_index"], b["env_index"])
    assert (out["paths"] - b["paths"]).abs().max() > 1e-3
    # negative control: moving the paths but not the scene changes the clearance
    assert (sdf(out["paths"], b["scene"]) - sdf(b["paths"], b["scene"])).abs().max() > 1e-3


@given(seed=st.integers(0, 2**31 - 1))
def test_roll_is_r1_in_the_reduced_frame(seed):
    b = batch(seed)
    out = RollAugmentation()(b, torch.Generator().manual_seed(seed))
    assert torch.allclose(out["start"], b["start"], atol=1e-12) and torch.allclose(out["goal"], b["goal"],
                                                                                   atol=1e-12)
    assert torch.allclose(sdf(out["paths"], out["scene"]), sdf(b["paths"], b["scene"]), atol=1e-10)
    R, m, _ = query_frame(b["start"], b["goal"])
    p, q = to_frame_points(b["paths"], R, m), to_frame_points(out["paths"], R, m)
    # R_1(theta): axial coordinate fixed, (y, z) turned by one angle per row
    assert torch.allclose(p[..., 0], q[..., 0], atol=1e-12)
    ang = torch.atan2(q[..., 2], q[..., 1]) - torch.atan2(p[..., 2], p[..., 1])
    ang = torch.remainder(ang - ang[:, 1:2], 2 * math.pi)
    ang = torch.minimum(ang, 2 * math.pi - ang)
    assert ang[:, 1:-1].max() < 1e-8


def test_augmentations_are_reproducible_with_a_generator():
    b = batch(0)
    for aug in (SE3Augmentation(), RollAugmentation()):
        o1 = aug(b, torch.Generator().manual_seed(7))
        o2 = aug(b, torch.Generator().manual_seed(7))
        assert torch.equal(o1["paths"], o2["paths"])


def test_float32_batches_stay_float32():
    b = batch(0)
    b = {k: (v.float() if k in ("paths", "start", "goal") else v) for k, v in b.items()}
    b["scene"] = b["scene"].to(dtype=torch.float32)
    for aug in (SE3Augmentation(), RollAugmentation()):
        out = aug(b)
        assert out["paths"].dtype == torch.float32 and out["scene"].sphere_centers.dtype == torch.float32
