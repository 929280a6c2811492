"""r = 0 for an equivariant field, > 0 for a planted non-equivariant one (negative controls)."""
import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from lit_symplan.eval.protocol import problem_set
from lit_symplan.eval.residual import flow_states, heldout_task, pulled_back, residual
from lit_symplan.eval.scene_code import scene_code_std
from lit_symplan.frames.equivariance import random_task


def _sphere_mean(scene):
    w = scene.sphere_mask.to(scene.sphere_centers.dtype)[..., None]
    return (scene.sphere_centers * w).sum(1) / w.sum(1)


def equivariant_field(x, t, scene, s, g):
    """SE(3)-equivariant by construction: built from differences of points only."""
    c = _sphere_mean(scene)
    return (g[:, None] - x) * (1 - t)[:, None, None] + 0.3 * (c[:, None] - x) * t[:, None, None]


def world_bias_field(x, t, scene, s, g):
    """Planted: a constant world-frame push breaks every rotation."""
    return equivariant_field(x, t, scene, s, g) + 0.2 * torch.tensor([0.0, 0.0, 1.0], dtype=x.dtype)


def roll_only_field(x, t, scene, s, g):
    """Equivariant under rolls about the s-g axis (which fix m) but not under translations."""
    u = (g - s) / (g - s).norm(dim=-1, keepdim=True)
    m2 = (0.5 * (s + g)).pow(2).sum(-1)
    return equivariant_field(x, t, scene, s, g) + (m2[:, None] * u)[:, None, :].expand_as(x)


FIELDS = [(equivariant_field, 0, 0), (world_bias_field, 1, 1), (roll_only_field, 0, 1)]


@pytest.mark.parametrize("field,so2_broken,se3_broken", FIELDS)
@given(seed=st.integers(0, 2**31 - 1), K=st.sampled_from([9, 32]))
def test_residual_detects_exactly_the_broken_actions(field, so2_broken, se3_broken, seed, K):
    g = torch.Generator().manual_seed(seed)
    task = random_task(g, batch=3)
    for action, broken in (("so2", so2_broken), ("se3", se3_broken)):
        r = residual(field, task, K=K, action=action, generator=g)
        assert (r["r"] > 1e-3) if broken else (r["r"] < 1e-9), (action, r)
        assert r["orbit_identity_error"] < 1e-9          # Prop. 4: |f|^2 = |Af|^2 + |f - Af|^2 on the orbit
        assert 0 <= r["budget_share"] <= 1 + 1e-9 if action == "so2" else True


def test_budget_share_is_r_squared_scaled():
    g = torch.Generator().manual_seed(0)
    r = residual(world_bias_field, random_task(g, batch=4), K=9, action="so2")
    assert r["budget_share"] == pytest.approx(r["r"] ** 2 * r["norm_Af"] ** 2 / r["norm_f"] ** 2)


def test_bad_arguments():
    g = torch.Generator().manual_seed(0)
    task = random_task(g, batch=2)
    with pytest.raises(ValueError, match="action"):
        residual(equivariant_field, task, action="so3")
    with pytest.raises(ValueError, match="K"):
        residual(equivariant_field, task, K=0)


def test_flow_states_and_real_field():
    from lit_symplan.frames import Reduced, World
    from lit_symplan.models import VelocityField, cpu_network
    from lit_symplan.objectives import FlowMatching
    torch.manual_seed(0)
    base = heldout_task(envs=[250, 251], pairs=2, dtype=torch.float64)
    fm = FlowMatching(prior_std=0.1)
    out, trans = {}, {}
    for frame in (World(), Reduced()):
        field = VelocityField(frame, cpu_network(frame)).double().eval()
        states = flow_states(field, fm.prior, base["scene"], base["start"], base["goal"], steps=2,
                             generator=torch.Generator().manual_seed(1))
        assert states["x"].shape == (8, 64, 3) and states["scene"].batch_shape == (8,)
        out[type(frame).__name__] = residual(field, states, K=9, action="se3",
                                             generator=torch.Generator().manual_seed(2))
        g = torch.Generator().manual_seed(3)
        shifts = [(torch.eye(3, dtype=torch.float64).expand(8, 3, 3),
                   0.5 * torch.randn(8, 3, generator=g, dtype=torch.float64)) for _ in range(3)]
        f = field(states["x"], states["t"], states["scene"], states["start"], states["goal"])
        trans[type(frame).__name__] = float((pulled_back(field, states,
                                                         shifts) - f).abs().max() / f.abs().max())
    # untrained world network is far from SE(3)-equivariant; the reduced one only through its roll
    assert out["World"]["r"] > 1e-2 and out["Reduced"]["r"] > 0
    # the reduced frame is centred at the query's midpoint: translations act trivially on it
    assert trans["Reduced"] < 1e-12 and trans["World"] > 1e-2


def test_scene_code_std_world_is_exactly_constant():
    from lit_symplan.frames import Reduced, World
    from lit_symplan.models import VelocityField, cpu_network
    problems, scenes = problem_set(envs=[250, 251], pairs=3)
    torch.manual_seed(0)
    w = scene_code_std(VelocityField(World(), cpu_network(World())).eval(), problems, scenes)
    r = scene_code_std(VelocityField(Reduced(), cpu_network(Reduced())).eval(), problems, scenes)
    assert w["mean"] == 0.0 and w["dim"] == 128
    assert r["mean"] > 1e-4


@pytest.mark.parametrize("progress", [True, False])
def test_the_residual_stage_shows_progress_and_says_how_to_skip_it(progress, capsys):
    from types import SimpleNamespace

    from lit_symplan.eval.residual import RESIDUAL_PROGRESS, planner_residuals
    from lit_symplan.frames import World
    from lit_symplan.models import VelocityField, cpu_network
    from lit_symplan.objectives import FlowMatching
    torch.manual_seed(0)
    field = VelocityField(World(), cpu_network(World())).eval()
    planner = SimpleNamespace(field=field, objective=FlowMatching(prior_std=0.1), parameters=field.parameters)
    res = planner_residuals(planner, envs=[250], pairs=1, steps=1, Ks=(2,), actions=("so2",),
                            progress=progress)
    assert [r["K"] for r in res] == [2]
    err = capsys.readouterr().err
    assert (RESIDUAL_PROGRESS in err) == progress and "--no-residual" in RESIDUAL_PROGRESS


@pytest.mark.parametrize("progress", [True, False])
def test_the_floors_stage_shows_progress_and_says_how_to_skip_it(progress, capsys):
    from lit_symplan.eval.floors import compute_floors
    problems, scenes = problem_set([250], 1)
    compute_floors(problems, scenes, samples=2, stds=(0.1,), progress=progress)
    assert ("floors (skip them: --no-floors)" in capsys.readouterr().err) == progress
