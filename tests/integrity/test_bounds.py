"""Sizes without a sensible bound are refused with one line naming the bound (constants.py):
samples per query, integration steps; the bound itself is accepted (the positive control)."""
from pathlib import Path

import numpy as np
import pytest
import torch

from lit_symplan import Planner
from lit_symplan.benchmark import make_scene
from lit_symplan.cli.main import main as cli
from lit_symplan.constants import MAX_SAMPLES, MAX_STEPS
from lit_symplan.eval.compute_matched import parse_steps
from lit_symplan.frames import Reduced
from lit_symplan.geometry.validate import check_bounded
from lit_symplan.models import VelocityField, tiny_network
from lit_symplan.objectives import DDPM, FlowMatching

CKPT = Path(__file__).resolve().parents[2] / "checkpoints" / "reduced_cpu.ckpt"
START, GOAL = np.array([0.2, -0.1, -0.3]), np.array([-0.8, 0.6, 0.1])     # free in make_scene(3)


@pytest.fixture(scope="module")
def planner():
    torch.manual_seed(0)
    return Planner(VelocityField(Reduced(), tiny_network(Reduced())), FlowMatching())


def test_planner_refuses_samples_and_steps_beyond_the_bound(planner):
    scene = make_scene(3)
    with pytest.raises(ValueError, match=f"num_samples must be <= {MAX_SAMPLES} \\(MAX_SAMPLES"):
        planner.sample(scene, START, GOAL, num_samples=MAX_SAMPLES + 1, steps=1)
    with pytest.raises(ValueError, match=f"steps must be <= {MAX_STEPS} \\(MAX_STEPS"):
        planner.sample(scene, START, GOAL, num_samples=1, steps=MAX_STEPS + 1)
    assert check_bounded("num_samples", MAX_SAMPLES, MAX_SAMPLES, "MAX_SAMPLES") == MAX_SAMPLES  # the bound
    assert planner.sample(scene, START, GOAL, num_samples=2, steps=MAX_STEPS // 1000).shape == (2, 64, 3)


@pytest.mark.parametrize("make", [lambda n: FlowMatching(steps=n),
                                  lambda n: DDPM(steps=n, train_timesteps=MAX_STEPS),
                                  lambda n: DDPM(train_timesteps=n)])
def test_objectives_refuse_steps_beyond_the_bound(make):
    make(MAX_STEPS)
    with pytest.raises(ValueError, match="MAX_STEPS"):
        make(MAX_STEPS + 1)


def test_steps_list_beyond_the_bound():
    assert parse_steps(f"1,{MAX_STEPS}") == [1, MAX_STEPS]
    with pytest.raises(ValueError, match="MAX_STEPS"):
        parse_steps("8,100000000")


def _one_line_error(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:"), err
    return err[0]


@pytest.mark.parametrize("args,bound", [
    (["--planner", "straight", "--samples", str(10 ** 7)], "MAX_SAMPLES"),
    (["--ckpt", str(CKPT), "--samples", str(10 ** 7)], "MAX_SAMPLES"),
    (["--ckpt", str(CKPT), "--steps", "100000000"], "MAX_STEPS"),
])
def test_evaluate_refuses_unbounded_sizes_in_one_line(args, bound, tmp_path, capsys):
    code = cli(["evaluate", *args, "--envs", "250", "--pairs", "1", "--no-floors", "--no-residual",
                "--no-progress", "--out", str(tmp_path / "out")])
    assert code == 2 and bound in _one_line_error(capsys)
    assert not (tmp_path / "out" / "results.npz").exists()
