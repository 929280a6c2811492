"""Cost guidance (objectives/guidance.py): it lowers the collision cost of an untrained planner's
samples, weight 0 changes nothing, endpoints stay pinned, and bad settings are one-line errors."""

import functools

import numpy as np
import pytest
import torch

from lit_symplan import Planner
from lit_symplan.geometry import path_clearance
from lit_symplan.geometry.scene import Scene
from lit_symplan.objectives import DDPM, FlowMatching
from lit_symplan.objectives.guidance import SCHEDULES, CollisionGuidance, CostGuidance, collision_hinge


def sphere_on_the_line() -> Scene:
    """A sphere of radius 0.3 at the origin, the query from (-0.8, 0, 0) to (0.8, 0, 0) through it
    (and a small box in a far corner, out of the way)."""
    return Scene(
        np.zeros((1, 3)), np.array([0.3]), np.full((1, 3), 0.9), np.full((1, 3), 0.05), np.eye(3)[None]
    )


START, GOAL = np.array([-0.8, 0.0, 0.0]), np.array([0.8, 0.0, 0.0])


@functools.lru_cache(maxsize=None)
def untrained_planner():
    torch.manual_seed(0)
    return Planner.from_config("configs/cells/reduced.yaml", "configs/scale/tiny.yaml")


def penetration(x, scene):
    """Summed hinge (margin 0) of the waypoints and midpoints, per sample."""
    sc = scene.to_torch(dtype=x.dtype)
    return collision_hinge(x, sc.repeat(x.shape[0]) if not sc.is_batched else sc, margin=0.0)


def draw(guidance=None, planner=None, n=8):
    p = planner or untrained_planner()
    return p.sample(
        sphere_on_the_line(),
        START,
        GOAL,
        num_samples=n,
        steps=4,
        generator=torch.Generator().manual_seed(3),
        guidance=guidance,
    )


def test_guidance_reduces_penetration_of_an_untrained_planner():
    plain = draw()
    guided = draw(CollisionGuidance(weight=0.5))
    before, after = penetration(plain, sphere_on_the_line()), penetration(guided, sphere_on_the_line())
    assert float(before.min()) > 0.1  # every unguided sample runs through the sphere
    assert float(after.mean()) < 0.1 * float(before.mean()), (before, after)
    free = path_clearance(guided.double(), sphere_on_the_line()) >= 0
    assert free.float().mean() > (path_clearance(plain.double(), sphere_on_the_line()) >= 0).float().mean()
    assert torch.equal(guided[:, 0], torch.as_tensor(START, dtype=guided.dtype).expand(8, 3))
    assert torch.equal(guided[:, -1], torch.as_tensor(GOAL, dtype=guided.dtype).expand(8, 3))


def test_more_weight_pushes_harder_and_weight_zero_is_no_guidance():
    plain = draw()
    assert torch.equal(draw(CollisionGuidance(weight=0.0, final_steps=0)), plain)
    scene = sphere_on_the_line()
    costs = [
        float(penetration(draw(CollisionGuidance(weight=w, final_steps=0)), scene).mean())
        for w in (0.0, 0.1, 0.4)
    ]
    assert costs[0] > costs[1] > costs[2], costs


def test_final_steps_only_add_guidance_steps():
    """final_steps adds guidance-only steps: with a zero-weight schedule at every t < 1 and weight at
    t = 1 only, the samples differ from the plain ones exactly by those steps."""
    scene = sphere_on_the_line()
    late = CollisionGuidance(weight=0.5, schedule=lambda t: 1.0 if t >= 1 else 0.0, final_steps=3)
    plain, guided = draw(), draw(late)
    sc = scene.to_torch(dtype=plain.dtype).repeat(plain.shape[0])
    x = plain
    for _ in range(3):
        x = x + 0.25 * late.correction(x, 1.0, sc)
    assert torch.allclose(guided, x, atol=1e-6)
    assert float(penetration(guided, scene).mean()) < float(penetration(plain, scene).mean())


@pytest.mark.parametrize("objective", [FlowMatching(steps=4), DDPM(steps=4)], ids=["fm", "ddpm"])
def test_guidance_with_a_zero_field_projects_out_of_the_obstacle(objective):
    """Both objectives: with a field that predicts 0, guidance alone moves the samples outwards."""
    scene = Scene.stack([sphere_on_the_line()] * 6).to_torch(dtype=torch.float64)
    s = torch.tensor(START).expand(6, 3).clone()
    g = torch.tensor(GOAL).expand(6, 3).clone()
    x0 = objective.prior(s, g, torch.Generator().manual_seed(0))

    def zero(x, t, *args):
        return torch.zeros_like(x)

    plain = objective.sample(zero, scene, s, g, x0=x0)
    guided = objective.sample(zero, scene, s, g, x0=x0, guidance=CollisionGuidance(weight=1.0))
    assert float(collision_hinge(guided, scene, margin=0).mean()) < 0.2 * float(
        collision_hinge(plain, scene, margin=0).mean()
    )
    assert torch.equal(guided[:, 0], s) and torch.equal(guided[:, -1], g)


def test_schedules():
    g = CollisionGuidance(weight=2.0, schedule="linear")
    assert g.weight_at(0.0) == 0.0 and g.weight_at(0.5) == 1.0 and g.weight_at(1.0) == 2.0
    assert CollisionGuidance(weight=2.0, schedule="constant").weight_at(0.0) == 2.0
    assert CollisionGuidance(weight=2.0, schedule="decreasing").weight_at(1.0) == 0.0
    assert CollisionGuidance(weight=1.0, schedule="quadratic").weight_at(0.5) == 0.25
    assert set(SCHEDULES) == {"constant", "linear", "quadratic", "decreasing"}
    d = CollisionGuidance(weight=0.5).describe()
    assert d["weight"] == 0.5 and d["cost"] == "collision_hinge" and d["schedule"] == "constant"


@pytest.mark.parametrize(
    "kwargs,message",
    [
        (dict(weight=-1.0), "guidance weight must be a finite number >= 0"),
        (dict(weight=float("nan")), "guidance weight must be a finite number >= 0"),
        (dict(weight=True), "guidance weight must be a finite number >= 0"),
        (dict(weight=1.0, margin=-0.1), "guidance margin must be a finite number >= 0"),
        (dict(weight=1.0, schedule="cosine"), "unknown guidance schedule 'cosine'"),
        (dict(weight=1.0, schedule=3), "guidance schedule must be a name or a callable"),
        (dict(weight=1.0, schedule=lambda t: -t), "guidance schedule(0.1) = -0.1"),
        (dict(weight=1.0, schedule=lambda t: float("inf")), "guidance schedule(0) = inf"),
        (dict(weight=1.0, final_steps=1.5), "final_steps must be an integer >= 0"),
        (dict(weight=1.0, final_steps=-1), "final_steps must be an integer >= 0"),
        (dict(weight=1.0, smoothing=-2.0), "guidance smoothing must be a finite number >= 0"),
    ],
)
def test_bad_settings_are_one_line_errors(kwargs, message):
    with pytest.raises(ValueError, match=None) as exc:
        CollisionGuidance(**kwargs)
    assert message in str(exc.value) and "\n" not in str(exc.value)


def test_smoothing_is_the_sobolev_gradient():
    """smoothing s solves (I + s A) y = g over the interior waypoints (A the second difference,
    ends pinned): checked against the equation itself, not the cached inverse. A lone push spreads
    to its neighbours with its sum kept (A annihilates constants away from the ends), a smooth
    gradient passes nearly unchanged, and s = 0 is the raw gradient, bit for bit."""
    n = 64
    g = torch.zeros(1, n, 3, dtype=torch.float64)
    g[0, 32] = torch.tensor([1.0, -2.0, 0.5])
    y = CollisionGuidance(weight=1.0, smoothing=9.0).smooth(g)
    yi = y[0, 1:-1]
    residual = yi + 9.0 * (2 * yi - torch.cat([yi[1:], yi[-1:] * 0]) - torch.cat([yi[:1] * 0, yi[:-1]]))
    assert torch.allclose(residual, g[0, 1:-1], atol=1e-12)
    assert torch.equal(y[0, 0], g[0, 0]) and torch.equal(y[0, -1], g[0, -1])
    assert float(y[0, 32].norm()) < 0.3 * float(g[0, 32].norm())          # the peak is spread out
    assert float(y[0, 29].norm()) > 0.05 * float(g[0, 32].norm())         # onto its neighbours
    assert torch.allclose(y[0].sum(0), g[0].sum(0), rtol=1e-3)           # the same total push
    tau = torch.linspace(0, 1, n, dtype=torch.float64)
    bump = torch.sin(torch.pi * tau)[None, :, None] * torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64)
    assert float((CollisionGuidance(weight=1.0, smoothing=9.0).smooth(bump) - bump).abs().max()) < 0.03
    assert CollisionGuidance(weight=1.0, smoothing=0.0).smooth(g) is g


def test_smoothed_guidance_is_smoother_and_still_pushes_out():
    """What the guidance adds to the untrained (rough) samples is smoother with smoothing on."""
    scene = sphere_on_the_line()
    plain = draw()
    raw = draw(CollisionGuidance(weight=0.5, smoothing=0.0))
    smooth = draw(CollisionGuidance(weight=0.5, smoothing=9.0))

    def roughness(x):
        return float((x[:, 2:] - 2 * x[:, 1:-1] + x[:, :-2]).norm(dim=-1).mean())

    pushed_raw, pushed_smooth = roughness(raw - plain), roughness(smooth - plain)
    assert pushed_smooth < 0.5 * pushed_raw, (pushed_smooth, pushed_raw)
    assert float(penetration(smooth, scene).mean()) < 0.1 * float(penetration(draw(), scene).mean())
    assert torch.equal(smooth[:, 0], raw[:, 0]) and torch.equal(smooth[:, -1], raw[:, -1])


def test_bad_guidance_objects_and_costs():
    with pytest.raises(ValueError, match="cost must be callable"):
        CostGuidance("hinge", weight=1.0)
    with pytest.raises(ValueError, match="guidance must be a CostGuidance"):
        draw(guidance=0.5)
    bad = CostGuidance(lambda x, scene: x.sum(), weight=1.0)  # one number, not one per sample
    with pytest.raises(ValueError, match="one value per sample"):
        draw(guidance=bad)


def test_compiled_hinge_gradient_equals_autograd():
    """The numba closed form and torch autograd of collision_hinge agree (padded batched scenes,
    points inside boxes and spheres included), with and without midpoints."""
    from lit_symplan.frames import random_task

    task = random_task(torch.Generator().manual_seed(5), batch=6)
    x = task["x"] * 0.8
    for midpoints in (True, False):
        kw = dict(weight=1.0, margin=0.1, midpoints=midpoints)
        a = CollisionGuidance(compiled=False, **kw).gradient(x, task["scene"])
        c = CollisionGuidance(**kw).gradient(x, task["scene"])
        assert float(a.abs().sum()) > 10  # many points inside the hinge
        assert torch.allclose(a, c, atol=1e-12), float((a - c).abs().max())
    with pytest.raises(ValueError, match="batched over 6 rows, the samples over 2"):
        CollisionGuidance(weight=1.0).gradient(x[:2], task["scene"])
