"""A scene without obstacles is planned: the field, the sampler (with and without guidance), the
hybrid and the evaluator's scorer all answer, and the straight line is a valid answer."""
import numpy as np
import pytest
import torch

from lit_symplan import Planner
from lit_symplan.constants import MAX_CLEARANCE
from lit_symplan.eval.metrics import score_paths
from lit_symplan.frames import Reduced, World
from lit_symplan.geometry import Scene
from lit_symplan.models import DilatedTCN, PointNetEncoder, VelocityField, masked_max, tiny_network
from lit_symplan.objectives import FlowMatching
from lit_symplan.objectives.guidance import CollisionGuidance
from lit_symplan.planners import PLANNERS, Hybrid
from lit_symplan.planners.common import straight_line

EMPTY = Scene(np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3, 3)))
START, GOAL = np.array([-0.5, 0.1, 0.0]), np.array([0.6, -0.2, 0.3])


def _networks():
    torch.manual_seed(0)
    yield "world", World(), tiny_network(World())
    yield "reduced", Reduced(), tiny_network(Reduced())
    yield "so2", Reduced(), tiny_network(Reduced(), equivariant=True)
    yield "local", Reduced(), tiny_network(Reduced(), local_geometry=True)
    yield "attention", Reduced(), DilatedTCN(channels=16, n_blocks=2, dilations=(1, 2), time_dim=16,
                                             encoder=PointNetEncoder(16, 16, 2), obstacle_attention=1)


PLANNER_CASES = [pytest.param(f, n, id=name) for name, f, n in _networks()]


def test_masked_max_of_no_obstacles_is_zero():
    h, mask = torch.randn(3, 0, 5), torch.zeros(3, 0, dtype=torch.bool)
    assert torch.equal(masked_max(h, mask), torch.zeros(3, 5))
    with pytest.raises(IndexError):          # negative control: the plain reduction has nothing to take
        h.amax(1)


@pytest.mark.parametrize("frame,net", PLANNER_CASES)
def test_sampler_plans_an_empty_scene(frame, net):
    planner = Planner(VelocityField(frame, net), FlowMatching()).double()
    x = planner.sample(EMPTY, START, GOAL, num_samples=3, steps=2, generator=torch.Generator().manual_seed(0))
    assert x.shape == (3, 64, 3) and torch.isfinite(x).all()
    assert np.array_equal(x[:, 0].numpy(), np.tile(START, (3, 1)))
    g = planner.sample(EMPTY, START, GOAL, num_samples=2, steps=2, guidance=CollisionGuidance(weight=1.0),
                       generator=torch.Generator().manual_seed(0))
    assert torch.isfinite(g).all()


def test_hybrid_plans_an_empty_scene():
    planner = Planner(VelocityField(Reduced(), tiny_network(Reduced())), FlowMatching())
    r = Hybrid(planner, samples=3, steps=2).plan(EMPTY, START, GOAL, np.random.default_rng(0))
    assert r.success and r.info["stage"] == "learned" and r.path.shape == (64, 3)


@pytest.mark.parametrize("name", sorted(PLANNERS))
def test_classical_planners_plan_an_empty_scene(name):
    r = PLANNERS[name]().plan(EMPTY, START, GOAL, np.random.default_rng(0))
    assert r.success and np.array_equal(r.path[0], START) and np.array_equal(r.path[-1], GOAL)


def test_scored_clearance_is_finite_and_capped():
    paths = straight_line(START, GOAL)[None, None]
    c = score_paths(paths, np.array([0]), Scene.stack([EMPTY]))
    assert c.shape == (1, 1) and c[0, 0] == MAX_CLEARANCE


@pytest.mark.slow
def test_evaluate_a_checkpoint_at_clutter_zero(tmp_path, capsys):
    from pathlib import Path

    from lit_symplan.cli.main import main as cli
    from lit_symplan.eval.results import load_results, recheck
    ckpt = Path(__file__).resolve().parents[2] / "checkpoints" / "reduced_cpu.ckpt"
    assert cli(["evaluate", "--ckpt", str(ckpt), "--envs", "250-251", "--pairs", "1", "--samples", "2",
                "--clutter", "0", "--no-floors", "--no-residual", "--no-progress",
                "--out", str(tmp_path)]) == 0
    d = load_results(tmp_path / "results.npz")
    assert d["free"].all() and np.all(d["clearance"] == MAX_CLEARANCE)
    assert recheck(d)["ok"]
