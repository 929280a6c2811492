"""Planner.sample(temperature=...) and `evaluate --temperature` on a tiny trained checkpoint."""
import json

import numpy as np
import pytest
import torch

from lit_symplan import Planner
from lit_symplan.benchmark import make_scene
from lit_symplan.cli.main import main as cli

START, GOAL = np.array([0.2, -0.1, -0.3]), np.array([-0.8, 0.6, 0.1])


def test_planner_temperature(tiny_run):
    planner = Planner.from_checkpoint(tiny_run / "ckpt" / "last.ckpt")
    scene = make_scene(3)

    def draw(**kw):
        return planner.sample(scene, START, GOAL, num_samples=4, steps=4,
                              generator=torch.Generator().manual_seed(5), **kw)

    base = draw()
    assert torch.equal(draw(temperature=1.0), base)
    cool = draw(temperature=0.3)
    assert not torch.equal(cool, base)
    assert torch.equal(cool[:, 0], torch.as_tensor(START).expand(4, 3))
    with pytest.raises(ValueError, match="temperature must be a finite number > 0"):
        draw(temperature=-0.5)


def test_evaluate_temperature_is_recorded_and_refused_for_classical(tiny_run, tmp_path, capsys):
    out = tmp_path / "cool"
    assert cli(["evaluate", "--ckpt", str(tiny_run / "ckpt" / "last.ckpt"), "--envs", "250", "--pairs", "1",
                "--samples", "2", "--steps", "2", "--temperature", "0.5", "--no-floors", "--no-residual",
                "--no-progress", "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["config"]["temperature"] == 0.5 and m["planner_name"].endswith("@T0.5")
    capsys.readouterr()
    assert cli(["evaluate", "--planner", "straight", "--envs", "250", "--pairs", "1", "--no-floors",
                "--no-progress", "--temperature", "0.5", "--out", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--temperature 0.5 is for a checkpoint's sampling" in err[0]
