"""Scenes and queries are validated where they enter: Planner.sample/sample_batch, sdf,
path_clearance, the evaluation protocol; each bad input is a one-line ValueError naming it."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from lit_symplan import Planner
from lit_symplan.benchmark import make_scene
from lit_symplan.geometry import Scene, path_clearance, sdf

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
START, GOAL = np.array([0.2, -0.1, -0.3]), np.array([-0.8, 0.6, 0.1])     # free in make_scene(3)


@pytest.fixture(scope="module")
def planner():
    torch.manual_seed(0)
    return Planner.from_config(CONFIGS / "cells" / "reduced.yaml", CONFIGS / "scale" / "tiny.yaml")


def _broken(kind):
    s = make_scene(3)
    r, c, h, R = (s.sphere_radii.copy(), s.sphere_centers.copy(), s.box_half_extents.copy(),
                  s.box_rotations.copy())
    if kind == "nan radius":
        r[0] = np.nan
    elif kind == "nan centre":
        c[0, 1] = np.nan
    elif kind == "nan rotation":
        R[0, 0, 0] = np.nan
    elif kind == "negative radius":
        r[0] = -0.1
    elif kind == "zero extent":
        h[0, 2] = 0.0
    elif kind == "skew rotation":
        R[0] = R[0] * 1.5
    return s.replace(sphere_radii=r, sphere_centers=c, box_half_extents=h, box_rotations=R)


BROKEN = [("nan radius", "sphere_radii contains NaN"), ("nan centre", "sphere_centers contains NaN"),
          ("nan rotation", "box_rotations contains NaN"), ("negative radius", "negative sphere radius"),
          ("zero extent", "zero half extent"), ("skew rotation", "not orthonormal")]


def _one_line(exc_info, match):
    msg = str(exc_info.value)
    assert "\n" not in msg and match in msg
    return msg


@pytest.mark.parametrize("kind,match", BROKEN)
def test_a_broken_scene_is_refused_at_every_entry(planner, kind, match):
    bad = _broken(kind)
    pts = np.zeros((4, 3))
    with pytest.raises(ValueError) as e:
        planner.sample(bad, START, GOAL, num_samples=2, steps=2)
    _one_line(e, match)
    with pytest.raises(ValueError) as e:
        planner.sample_batch(Scene.stack([bad, make_scene(3)]), np.stack([START] * 2), np.stack([GOAL] * 2),
                             num_samples=2, steps=2)
    _one_line(e, match)
    with pytest.raises(ValueError) as e:
        sdf(pts, bad)
    _one_line(e, match)
    with pytest.raises(ValueError) as e:
        path_clearance(np.linspace(START, GOAL, 64), bad)
    _one_line(e, match)


def test_the_same_entries_take_a_good_scene(planner):
    """Control: the unbroken scene goes through each entry above."""
    good = _broken("none")
    assert planner.sample(good, START, GOAL, num_samples=2, steps=2).shape == (2, 64, 3)
    assert np.isfinite(sdf(np.zeros((4, 3)), good)).all()
    padded = Scene.stack([make_scene(3), make_scene(4, n_spheres=3)])      # zero-radius padding with counts
    assert planner.sample_batch(padded, np.stack([START] * 2), np.stack([START + 0.5] * 2),
                                num_samples=1, steps=1, check_endpoints=False).shape == (2, 1, 64, 3)


def test_a_nan_centre_no_longer_contains_every_point():
    with pytest.raises(ValueError, match="sphere_centers contains NaN"):
        sdf(np.array([[5.0, 5.0, 5.0]]), _broken("nan centre"))


@pytest.mark.parametrize("start,match", [(np.array([1e6, 0.0, 0.0]), "start is outside the workspace"),
                                         (np.array([0.0, -1.2, 0.0]), "start is outside the workspace")])
def test_queries_outside_the_workspace_are_refused(planner, start, match):
    with pytest.raises(ValueError) as e:
        planner.sample(make_scene(3), start, GOAL, num_samples=2, steps=2, check_endpoints=False)
    _one_line(e, match)
    edge = np.array([1.05, 0.0, 0.0])                                     # within the tolerance: accepted
    assert planner.sample(make_scene(3), edge, GOAL, num_samples=1, steps=1,
                          check_endpoints=False).shape == (1, 64, 3)


@pytest.mark.parametrize("kw,match", [({"num_samples": 2.5}, "num_samples must be an integer >= 1, got 2.5"),
                                      ({"num_samples": True}, "num_samples must be an integer"),
                                      ({"num_samples": 0}, "num_samples must be >= 1"),
                                      ({"steps": 1.5}, "steps must be an integer >= 0")])
def test_counts_must_be_integers(planner, kw, match):
    args = {"num_samples": 2, "steps": 2, **kw}
    with pytest.raises(ValueError) as e:
        planner.sample(make_scene(3), START, GOAL, **args)
    _one_line(e, match)
    assert planner.sample(make_scene(3), START, GOAL, num_samples=np.int64(2), steps=2).shape[0] == 2


def test_device_errors_say_what_is_wrong(tmp_path, monkeypatch, capsys):
    from lit_symplan.cli.main import main as cli
    from lit_symplan.planner import check_device
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    with pytest.raises(ValueError, match="'cuda': CUDA is not available on this machine"):
        check_device("cuda")
    with pytest.raises(ValueError, match="'gpu7' is not a torch device"):
        check_device("gpu7")
    check_device("cpu")
    ckpt = tmp_path / "x.ckpt"
    ckpt.write_bytes(b"not a checkpoint")
    assert cli(["evaluate", "--ckpt", str(ckpt), "--device", "cuda", "--envs", "250", "--pairs", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "CUDA is not available" in err[0] and "readable" not in err[0]


def test_the_protocol_validates_its_scenes():
    from lit_symplan.eval.floors import GeodesicSampler
    from lit_symplan.eval.protocol import evaluate_sampler, problem_set
    problems, scenes = problem_set([250], 1)
    scenes[250] = _broken("negative radius")
    with pytest.raises(ValueError, match="environment 250: scene has a negative sphere radius"):
        evaluate_sampler(GeodesicSampler(), problems, scenes, samples=1, progress=False)
