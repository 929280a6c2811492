"""Planner: safe checkpoint loading, sampling contract, and velocity as the whole world pipeline."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from lit_symplan import Planner
from lit_symplan.benchmark import make_scene
from lit_symplan.geometry import Scene
from lit_symplan.geometry.se3 import apply_points, apply_scene, apply_vectors, random_rigid_motion

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
# free (sdf > 0.06) in make_scene(3) and make_scene(1); -START, -GOAL free in make_scene(2, n_spheres=10)
START, GOAL = np.array([0.2, -0.1, -0.3]), np.array([-0.8, 0.6, 0.1])


@pytest.fixture(scope="module")
def ckpt(tiny_run):
    return tiny_run / "ckpt" / "last.ckpt"


@pytest.fixture(scope="module")
def planner(ckpt):
    return Planner.from_checkpoint(ckpt)


@pytest.fixture(scope="module")
def scene():
    return make_scene(3)


def test_from_checkpoint_rebuilds_with_ema_weights(planner, ckpt):
    assert planner.name == "reduced" and not planner.training
    sd = torch.load(ckpt, weights_only=True)
    assert "current_model_state" in sd                     # EMA was on: state_dict holds the average
    for k, v in planner.state_dict().items():
        assert torch.equal(v, sd["state_dict"][k])
    raw = sd["current_model_state"]
    assert any(not torch.equal(raw[k], sd["state_dict"][k]) for k in raw)   # control: EMA != raw


def test_best_checkpoint_is_the_lowest_val_loss(tiny_run):
    best = list((tiny_run / "ckpt").glob("best-*.ckpt"))
    assert len(best) == 1
    cb = [v for k, v in torch.load(best[0],
                                   weights_only=True)["callbacks"].items() if k.startswith("ModelCheckpoint")]
    import csv
    rows = [r for r in csv.DictReader(open(tiny_run / "run" / "metrics.csv")) if r["val/loss"]]
    assert float(cb[0]["best_model_score"]) == pytest.approx(min(float(r["val/loss"]) for r in rows),
                                                             rel=1e-6)


def test_sample_contract(planner, scene):
    g = lambda: torch.Generator().manual_seed(7)  # noqa: E731
    x = planner.sample(scene, START, GOAL, num_samples=6, steps=8, generator=g())
    assert x.shape == (6, 64, 3) and x.dtype == torch.float64
    assert torch.equal(x[:, 0], torch.as_tensor(START).expand(6, 3))
    assert torch.equal(x[:, -1], torch.as_tensor(GOAL).expand(6, 3))
    assert torch.isfinite(x).all()
    assert torch.equal(x, planner.sample(scene, START, GOAL, num_samples=6, steps=8, generator=g()))
    other = planner.sample(scene, START, GOAL, num_samples=6, steps=8,
                           generator=torch.Generator().manual_seed(8))
    assert not torch.equal(x, other)                               # control: the seed matters
    x32 = planner.sample(scene.to_torch(torch.float32), torch.tensor(START, dtype=torch.float32),
                         torch.tensor(GOAL, dtype=torch.float32), num_samples=2, steps=2)
    assert x32.dtype == torch.float32 and torch.equal(x32[:, 0, :],
                                                      torch.tensor(START, dtype=torch.float32).expand(2, 3))


def test_sample_batch_shapes_and_per_query_endpoints(planner):
    scenes = Scene.stack([make_scene(1), make_scene(2, n_spheres=10)])
    s, g = np.stack([START, -START]), np.stack([GOAL, -GOAL])
    x = planner.sample_batch(scenes, s, g, num_samples=3, steps=4, generator=torch.Generator().manual_seed(0),
                             max_rows=4)
    assert x.shape == (2, 3, 64, 3)
    assert torch.equal(x[1, :, 0], torch.as_tensor(-START).expand(3, 3))
    with pytest.raises(ValueError, match="queries"):
        planner.sample_batch(scenes, s[:1], g[:1], num_samples=2)


def test_bad_queries_are_refused(planner, scene):
    with pytest.raises(ValueError, match="start/goal"):
        planner.sample(scene, START[:2], GOAL)
    with pytest.raises(ValueError, match="num_samples"):
        planner.sample(scene, START, GOAL, num_samples=0)


def test_a_start_or_goal_in_collision_is_refused_by_name(planner, scene):
    from lit_symplan.geometry.sdf import sdf
    inside = scene.sphere_centers[0]                             # the centre of an obstacle
    assert sdf(inside, scene) < 0
    with pytest.raises(ValueError, match=r"goal is in collision at index \[0\].*index = query"):
        planner.sample(scene, START, inside, num_samples=2, steps=2)
    scenes = Scene.stack([scene, scene])
    with pytest.raises(ValueError, match=r"start is in collision at index \[1\].*index = query"):
        planner.sample_batch(scenes, np.stack([START, inside]), np.stack([GOAL, GOAL]), num_samples=2,
                             steps=2)
    x = planner.sample(scene, START, inside, num_samples=2, steps=2, check_endpoints=False)   # opt-out
    assert x.shape == (2, 64, 3) and torch.equal(x[:, -1], torch.as_tensor(inside).expand(2, 3))


def test_velocity_broadcasts_an_unbatched_scene(planner, scene):
    x = torch.randn(3, 64, 3)
    v = planner.velocity(x, 0.3, scene, START, GOAL)
    vb = planner.velocity(x, torch.full((3,), 0.3), scene.to_torch().repeat(3),
                          torch.as_tensor(START).expand(3, 3), torch.as_tensor(GOAL).expand(3, 3))
    assert v.shape == (3, 64, 3) and torch.allclose(v, vb, atol=1e-6)
    assert planner.velocity(x[0], 0.3, scene, START, GOAL).shape == (64, 3)


# --------------------------------------------------------------- equivariance of the pipeline
@pytest.fixture(scope="module")
def untrained():
    return {cell: Planner.from_config(CONFIGS / "cells" / f"{cell}.yaml",
                                      CONFIGS / "scale" / "tiny.yaml").double()
            for cell in ("reduced", "world", "reduced_so2")}


# The reduced frame removes translations exactly but leaves a roll (paper Sec. 3.3), so only
# the SO(2) backbone is exactly SE(3)-equivariant; world / reduced are the negative controls.
@pytest.mark.parametrize("cell,rotate,equivariant", [("reduced", False, True), ("world", False, False),
                                                     ("reduced_so2", True, True), ("reduced", True, False)])
@given(seed=st.integers(0, 2**31 - 1))
def test_velocity_is_the_equivariant_world_pipeline(untrained, scene, cell, rotate, equivariant, seed):
    """v(T x, t | T s, T g, T O) = R v(x, t | s, g, O), through Planner.velocity (float64)."""
    p = untrained[cell]
    gen = torch.Generator().manual_seed(seed)
    x = torch.as_tensor(np.linspace(START, GOAL, 64)) + 0.1 * torch.randn(64, 3, generator=gen,
                                                                          dtype=torch.float64)
    R, t = random_rigid_motion(gen, (), translation_scale=0.5)
    R = R if rotate else torch.eye(3, dtype=torch.float64)
    sc = scene.to_torch()
    s, g = torch.as_tensor(START), torch.as_tensor(GOAL)
    v = p.velocity(x, 0.4, sc, s, g)
    v_moved = p.velocity(apply_points(R, t, x), 0.4, apply_scene(R, t, sc), apply_points(R, t, s),
                         apply_points(R, t, g))
    err = (v_moved - apply_vectors(R, v)).abs().max().item()
    assert (err < 1e-9) if equivariant else (err > 1e-4)


# --------------------------------------------------------------- untrusted checkpoints
class _Exploit:
    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (Path.touch, (Path(self.marker),))


def test_pickled_object_in_checkpoint_is_refused_without_running(tmp_path, ckpt):
    marker = tmp_path / "pwned"
    sd = torch.load(ckpt, weights_only=True)
    sd["hyper_parameters"]["evil"] = _Exploit(marker)
    bad = tmp_path / "evil.ckpt"
    torch.save(sd, bad)
    refusal = r"refused: it holds pickled objects beyond tensors and plain data \(GLOBAL \w+"
    with pytest.raises(ValueError, match=refusal):   # the message names what it would have run
        Planner.from_checkpoint(bad)
    assert not marker.exists()
    torch.load(bad, weights_only=False)                 # control: an unsafe load would have run it
    assert marker.exists()


@pytest.mark.parametrize("path,value", [(("objective", "class_path"), "torch.nn.Linear"),
                                        (("field", "init_args", "frame", "class_path"), "builtins.eval"),
                                        (("augmentation",), "os.system")])
def test_class_outside_the_package_is_refused(tmp_path, ckpt, path, value):
    sd = torch.load(ckpt, weights_only=True)
    node = sd["hyper_parameters"]
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    bad = tmp_path / "foreign.ckpt"
    torch.save(sd, bad)
    with pytest.raises(ValueError, match="not allowed|class_path mapping"):
        Planner.from_checkpoint(bad)


def test_checkpoint_without_config_or_file(tmp_path, ckpt):
    sd = torch.load(ckpt, weights_only=True)
    sd["hyper_parameters"] = {"lr": 1e-3}
    torch.save(sd, tmp_path / "noconf.ckpt")
    with pytest.raises(ValueError, match="stores no model config"):
        Planner.from_checkpoint(tmp_path / "noconf.ckpt")
    with pytest.raises(FileNotFoundError):
        Planner.from_checkpoint(tmp_path / "missing.ckpt")
    (tmp_path / "junk.ckpt").write_bytes(b"junk")
    with pytest.raises(ValueError, match="junk.ckpt is not a torch checkpoint"):
        Planner.from_checkpoint(tmp_path / "junk.ckpt")


def test_text_or_truncated_file_is_named_as_not_a_checkpoint(tmp_path, ckpt):
    text = tmp_path / "notes.ckpt"
    text.write_text("# a Markdown file, not a checkpoint\n" * 20)    # a pickle reader chokes on '#'
    cut = tmp_path / "cut.ckpt"
    cut.write_bytes(Path(ckpt).read_bytes()[: Path(ckpt).stat().st_size // 2])
    for bad in (text, cut):
        with pytest.raises(ValueError, match=f"{bad.name} is not a torch checkpoint"):
            Planner.from_checkpoint(bad)
    Planner.from_checkpoint(ckpt)                                    # control: the whole file loads
