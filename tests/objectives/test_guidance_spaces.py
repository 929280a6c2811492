"""Collision guidance in every state space: the hinge at the body points (each with its sphere
radius), carried to the space's tangent by its own map. Its gradient matches central finite
differences along the exponential map (float64), and the guided arm sampler is exactly
equivariant under turns about the base axis with the base-yaw field; negative control: a cost
that reads a world coordinate (a constant pull along world x on every sphere) breaks it."""
import numpy as np
import pytest
import torch

from lit_symplan.benchmark.scenes import make_scenes
from lit_symplan.geometry.spaces import SE3Poses, space_named
from lit_symplan.objectives import FlowMatching
from lit_symplan.objectives.guidance import CollisionGuidance, CostGuidance, check_guidance

H = 1e-6


def path(space, rng, n=6):
    """A wobbly path (1, n, dim) of ``space`` (float64 torch)."""
    if space.name == "panda":
        from lit_symplan.geometry.panda import panda
        m = panda()
        s, g = rng.uniform(m.lower + 0.2, m.upper - 0.2, size=(2, 7))
        x = s + np.linspace(0, 1, n)[:, None] * (g - s) + 0.05 * rng.normal(size=(n, 7))
        return torch.as_tensor(np.clip(x, m.lower, m.upper))[None]
    p = torch.as_tensor(rng.uniform(-0.6, 0.6, size=(1, n, 3)))
    return space.random_states(torch.Generator().manual_seed(int(rng.integers(1 << 30))), p)


def scene_of(space):
    if space.name == "panda":
        from lit_symplan.benchmark.tabletop import make_tabletop_scenes
        return make_tabletop_scenes([250]).to_torch()
    return make_scenes([250]).to_torch()


def finite_differences(g, x, scene, space):
    """Central differences of C along exp(x_i, +-h e_c), every interior waypoint i and tangent axis c."""
    out = torch.zeros(*x.shape[:-1], space.tangent_dim, dtype=torch.float64)
    for i in range(1, x.shape[1] - 1):
        for c in range(space.tangent_dim):
            u = torch.zeros(space.tangent_dim, dtype=torch.float64)
            u[c] = H
            vals = []
            for sign in (1, -1):
                y = x.clone()
                y[0, i] = space.expmap(x[0, i], sign * u)
                vals.append(g.value(y, scene, space)[0])
            out[0, i, c] = (vals[0] - vals[1]) / (2 * H)
    return out


CASES = [("r3", True), ("r3", False), ("se3", False), ("panda", True), ("panda", False)]


@pytest.mark.parametrize("name,midpoints", CASES)
def test_gradient_matches_finite_differences(name, midpoints):
    if name == "panda":
        pytest.importorskip("pytorch_kinematics")
    space = space_named(name)
    g = CollisionGuidance(weight=1.0, margin=0.3, midpoints=midpoints)       # wide: many points active
    rng = np.random.default_rng(0)
    for _ in range(2):
        x = path(space, rng)
        scene = scene_of(space)
        grad = g.gradient_in(x, scene, space)
        assert grad.shape == (*x.shape[:-1], space.tangent_dim) and g.value(x, scene, space)[0] > 0
        assert torch.equal(grad[:, 0], torch.zeros_like(grad[:, 0])) and bool((grad[:, 1:-1] != 0).any())
        fd = finite_differences(g, x, scene, space)
        err = float((fd - grad).abs().max())
        assert err < 1e-5 * max(1.0, float(grad.abs().max())), err


def test_point_costs_refuse_other_spaces_and_autograd_is_the_point_mass_only():
    with pytest.raises(ValueError, match="CollisionGuidance"):
        check_guidance(CostGuidance(lambda x, sc: x.sum((1, 2)), weight=1.0), SE3Poses())
    with pytest.raises(ValueError, match="compiled"):
        check_guidance(CollisionGuidance(weight=1.0, compiled=False), SE3Poses())
    assert check_guidance(CollisionGuidance(weight=1.0), SE3Poses()) is not None


class WorldPull(CollisionGuidance):
    """Not equivariant: the hinge plus a constant pull along world x on every moving sphere."""

    def _points(self, states, scene, space, rows):
        c, g = super()._points(states, scene, space, rows)
        pull = np.zeros((*states.shape[:-1], space.geometry_point_count, 3))
        pull[..., 0] = 0.2
        return c, g + space.pull_back(states, pull)


@pytest.mark.parametrize("guidance,equivariant", [
    (CollisionGuidance(weight=0.5, margin=0.3, final_steps=2), True),
    (CollisionGuidance(weight=0.5, margin=0.3, final_steps=2, smoothing=0.0), True),
    (CollisionGuidance(weight=0.5, margin=0.3, final_steps=2, clip=0.05), True),
    (WorldPull(weight=0.5, margin=0.3, final_steps=2), False)],
    ids=["smoothed", "raw", "clipped", "world-pull"])
@pytest.mark.parametrize("alpha", [0.4, -0.9])
def test_guided_arm_sampler_is_equivariant_under_base_turns(guidance, equivariant, alpha):
    pytest.importorskip("pytorch_kinematics")
    pytest.importorskip("pybullet_data")
    from lit_symplan.frames.base_yaw import BaseYaw
    from tests.arm.test_base_yaw import ARM, task, toy_field, turned
    x0, scene, s, g, _ = task(2)

    def field(x, t, sc, s_, g_):
        return 0.1 * BaseYaw().evaluate(toy_field, x, t, sc, s_, g_)

    fm = FlowMatching(steps=3)
    x = fm.sample(field, scene, s, g, x0=x0, guidance=guidance, space=ARM)
    x0_T, scene_T, s_T, g_T = turned(alpha, x0, scene, s, g)
    x_T = fm.sample(field, scene_T, s_T, g_T, x0=x0_T, guidance=guidance, space=ARM)
    unguided = fm.sample(field, scene, s, g, x0=x0, space=ARM)
    assert float((x - unguided).abs().max()) > 1e-2                       # the guidance did act
    err = float((x_T - turned(alpha, x, scene, s, g)[0]).abs().max())
    assert (err < 1e-9) if equivariant else (err > 1e-3), err


def test_clip_caps_each_waypoints_step_in_joint_space():
    """clip R: the arm's correction (the pulls of many spheres at a wide margin) has its norm capped
    at R at every waypoint, direction kept, and waypoints already under R are left bit for bit; a
    zero field's guided sample then moves no waypoint by more than R over the unit of flow time
    (steps x dt R). Negative control: unclipped, the same correction and the same sampler exceed R."""
    pytest.importorskip("pytorch_kinematics")
    space, R = space_named("panda"), 0.4
    x = path(space, np.random.default_rng(1), n=12)
    scene = scene_of(space)
    raw = CollisionGuidance(weight=0.2, margin=0.3).correction(x, 0.0, scene, space)
    cut = CollisionGuidance(weight=0.2, margin=0.3, clip=R).correction(x, 0.0, scene, space)
    n_raw, n_cut = raw.norm(dim=-1), cut.norm(dim=-1)
    assert float(n_raw.max()) > 1.2 * R and bool((n_raw[:, 1:-1] < R).any())    # both cases occur
    assert float(n_cut.max()) <= R * (1 + 1e-12)
    over = n_raw > R
    torch.testing.assert_close(n_cut[over], torch.full_like(n_cut[over], R), rtol=1e-12, atol=0)
    cos = (raw * cut).sum(-1)[over] / (n_raw[over] * n_cut[over])
    torch.testing.assert_close(cos, torch.ones_like(cos), rtol=1e-12, atol=1e-12)
    assert torch.equal(cut[~over], raw[~over])

    def zero(x, t, *args):
        return torch.zeros_like(x)

    fm = FlowMatching(steps=4)
    moved = {}
    for clip in (None, R):
        g = CollisionGuidance(weight=0.2, margin=0.3, final_steps=0, clip=clip)
        y = fm.sample(zero, scene, x[:, 0], x[:, -1], x0=x, guidance=g, space=space)
        moved[clip] = float((y - x).norm(dim=-1).max())
    assert moved[R] <= R * (1 + 1e-9) < moved[None], moved


@pytest.mark.parametrize("clip", [0, -1.0, float("nan"), float("inf"), True, "1"])
def test_a_bad_clip_is_a_one_line_error(clip):
    with pytest.raises(ValueError, match="guidance clip must be None \\(off\\) or a finite number > 0"):
        CollisionGuidance(weight=1.0, clip=clip)
