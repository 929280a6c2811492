"""Every shipped checkpoint loads and samples what it sampled when it was shipped.

data/shipped_samples.npz holds 4 samples (steps 8, seed 0, fp32 network) of held-out problem 70
from each checkpoint, and from reduced_cpu under 8-roll frame averaging, recorded before the
state-space refactor (the recipe pair's when it was shipped; fast_cpu's from the file as it was
before its planning defaults were rewritten, its weights untouched); a change of geometry, prior
or Euler step moves them."""
from pathlib import Path

import numpy as np
import pytest
import torch

from lit_symplan import Planner
from lit_symplan.benchmark import heldout_problems, make_scene
from lit_symplan.frames import FrameAveraging
from lit_symplan.models import VelocityField

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = np.load(Path(__file__).parent / "data" / "shipped_samples.npz")


def _sample(planner):
    p = heldout_problems()[70]
    return planner.sample(make_scene(p.env_index), p.start, p.goal, num_samples=4, steps=8,
                          generator=torch.Generator().manual_seed(0)).numpy()


SHIPPED = ["world_cpu", "reduced_cpu", "best_cpu", "world_recipe_cpu", "reduced_recipe_cpu", "fast_cpu"]


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_checkpoint_samples_as_shipped(name):
    planner = Planner.from_checkpoint(ROOT / "checkpoints" / f"{name}.ckpt", precision="32")
    np.testing.assert_allclose(_sample(planner), REFERENCE[name], rtol=0, atol=1e-5)
    if name == "reduced_cpu":
        fa = VelocityField(FrameAveraging(planner.field.frame, 8), planner.field.network)
        averaged = Planner(fa, planner.objective, precision="32")
        np.testing.assert_allclose(_sample(averaged), REFERENCE["reduced_cpu_fa8"], rtol=0, atol=1e-5)
