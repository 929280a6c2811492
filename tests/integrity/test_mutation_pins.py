"""Behaviours a mutation audit found unpinned, each now held by a fast unit test (seconds) that
fails when the small plausible bug is applied: DDIM's noise estimate on intermediate steps, the
full protocol's query count, the roll augmentation's whole circle, provenance re-deriving the
environment list, the sweep's newest best checkpoint, a val_envs count's highest shards, and the
rigid dense check's slerp sign alignment."""
from __future__ import annotations

import math
import os

import numpy as np
import pytest
import torch

from lit_symplan.objectives import DDPM, straight_line


# -- DDIM: the noise estimate eps = sqrt(1 - a) y + sqrt(a) v on every step -------------------------
class RecordingDDPMOracle:
    """The exact v-prediction for one data path x1, recording the states it is called at."""

    def __init__(self, obj: DDPM, x1):
        self.obj, self.x1, self.seen = obj, x1, []

    def __call__(self, x, t, scene, s, g):
        line = straight_line(s, g)
        y, y0 = (x - line) / self.obj.prior_std, (self.x1 - line) / self.obj.prior_std
        k = ((1 - t) * self.obj.T).round().long()
        a = self.obj.alpha_bar[k].to(x.dtype)[:, None, None]
        self.seen.append((y.clone(), a))
        eps = (y - a.sqrt() * y0) / (1 - a).sqrt()
        return a.sqrt() * eps - (1 - a).sqrt() * y0


def test_ddim_keeps_the_oracles_noise_on_every_intermediate_step():
    """On the exact field of one data path, deterministic DDIM moves along one noise direction:
    the state at every step is sqrt(a_k) y0 + sqrt(1 - a_k) eps_0. The final state is exact
    whatever the noise estimate (a -> 1), so only the intermediate states pin it."""
    from lit_symplan.frames.equivariance import random_task
    task = random_task(torch.Generator().manual_seed(0), batch=3)
    x1, scene, s, g = task["x"], task["scene"], task["start"], task["goal"]
    d = DDPM(steps=6)
    oracle = RecordingDDPMOracle(d, x1)
    d.sample(oracle, scene, s, g, generator=torch.Generator().manual_seed(1))
    y0 = (x1 - straight_line(s, g)) / d.prior_std
    (y_first, a_first), rest = oracle.seen[0], oracle.seen[1:]
    eps0 = (y_first - a_first.sqrt() * y0) / (1 - a_first).sqrt()
    assert len(rest) == 5
    for y, a in rest:
        want = a.sqrt() * y0 + (1 - a).sqrt() * eps0
        assert torch.allclose(y[:, 1:-1], want[:, 1:-1], atol=1e-9)


# -- the full protocol: 500 queries over the 50 held-out environments --------------------------------
def test_full_protocol_needs_the_full_query_count():
    from lit_symplan.eval.provenance import HELDOUT_QUERIES, is_full
    assert is_full("heldout", HELDOUT_QUERIES, 50, "learned", 20, 8)
    assert is_full("heldout", HELDOUT_QUERIES, 50, "classical", 1, None)
    assert not is_full("heldout", 100, 50, "classical", 1, None)       # --pairs 2 on all 50 envs
    assert not is_full("heldout", 100, 50, "learned", 20, 8)
    assert not is_full("heldout", HELDOUT_QUERIES, 49, "classical", 1, None)
    assert not is_full("seen", HELDOUT_QUERIES, 50, "classical", 1, None)


# -- roll augmentation: theta from the whole circle --------------------------------------------------
def test_roll_augmentation_draws_its_angle_from_the_whole_circle():
    from lit_symplan.frames import RollAugmentation
    from lit_symplan.frames.equivariance import random_task
    from lit_symplan.geometry import query_frame, to_frame_points
    task = random_task(torch.Generator().manual_seed(0), batch=4)
    b = {"paths": task["x"], "start": task["start"], "goal": task["goal"], "scene": task["scene"]}
    R, m, _ = query_frame(b["start"], b["goal"])
    p = to_frame_points(b["paths"], R, m)[:, 1]
    gen, aug, angles = torch.Generator().manual_seed(2), RollAugmentation(), []
    for _ in range(250):
        q = to_frame_points(aug(b, gen)["paths"], R, m)[:, 1]
        ang = torch.atan2(q[:, 2], q[:, 1]) - torch.atan2(p[:, 2], p[:, 1])
        angles.append(torch.remainder(ang, 2 * math.pi))                    # in [0, 2 pi)
    th = torch.cat(angles).numpy()
    counts = np.histogram(th, bins=4, range=(0, 2 * math.pi))[0]
    assert counts.min() > 0.2 * len(th), counts                             # each quarter ~ 25 %


# -- provenance: the environment list is re-derived from the file ------------------------------------
def _classical_results(envs=(250, 251), pairs=2):
    from lit_symplan.eval.provenance import make_provenance
    E, Q = len(envs), len(envs) * pairs
    d = {"free": np.ones((Q, 1), bool), "env_index": np.array(envs), "kind": np.array("classical"),
         "planner_name": np.array("straight"), "state_space": np.array("r3"),
         "sphere_count": np.full(E, 20), "box_count": np.full(E, 20)}
    d["provenance"] = make_provenance(d, {"config": {"pairs": pairs, "seed": 0}, "cell": "straight"})
    return d


def test_provenance_verification_rederives_the_environment_list():
    from lit_symplan.eval.provenance import verify
    d = _classical_results()
    verify(d, check_checkpoint=False)                                       # control
    d["provenance"]["protocol"]["envs"] = "252-253"                         # same count, other envs
    with pytest.raises(ValueError, match="envs"):
        verify(d, check_checkpoint=False)


# -- sweep: the newest best checkpoint when there are several ----------------------------------------
def test_sweep_evaluates_the_newest_best_checkpoint(tmp_path):
    from lit_symplan.cli.sweep import find_checkpoint
    d = tmp_path / "run" / "v" / "checkpoints"
    d.mkdir(parents=True)
    for t, name in enumerate(["best-009-90.ckpt", "last.ckpt", "best-001-10.ckpt", "best-004-40.ckpt"]):
        (d / name).write_text(name)
        os.utime(d / name, (1000 + t, 1000 + t))
    assert find_checkpoint(tmp_path / "run").name == "best-004-40.ckpt"     # newest, not first by name
    os.utime(d / "best-009-90.ckpt", (2000, 2000))
    assert find_checkpoint(tmp_path / "run").name == "best-009-90.ckpt"


# -- val_envs: a count takes the highest shards of the validation pool -------------------------------
def test_a_val_envs_count_takes_the_highest_shards_of_the_pool():
    from lit_symplan.data.datamodule import ExpertDataModule
    pick = ExpertDataModule._choose_val
    assert pick(3, list(range(250))) == [247, 248, 249]
    assert pick(2, [0, 1, 240, 242, 245, 249]) == [245, 249]
    assert pick(1, [0, 1, 240, 242]) == [242]
    assert pick(0, list(range(250))) == []


# -- the rigid dense check's slerp: the short arc, whatever the quaternions' signs -------------------
def test_rigid_slerp_takes_the_short_arc_when_the_quaternions_differ_in_sign():
    from lit_symplan.geometry.pose_collision import _slerp
    half = 0.1                                                # a 0.2 rad turn about x
    a = (1.0, 0.0, 0.0, 0.0)
    b = (-math.cos(half), -math.sin(half), 0.0, 0.0)          # the same rotation as +q, sign flipped
    out = np.empty(4)
    for t in (0.25, 0.5, 0.75):
        _slerp(*a, *b, t, out)
        want = np.array([math.cos(t * half), math.sin(t * half), 0.0, 0.0])
        assert min(np.abs(out - want).max(), np.abs(out + want).max()) < 1e-12, (t, out)
    _slerp(*a, *(-np.asarray(b)), 0.5, out)                   # control: the same sign
    assert np.allclose(np.abs(out), [math.cos(half / 2), math.sin(half / 2), 0, 0], atol=1e-12)
