"""The arm's two other ways of failing the dense check in the guidance's cost: the joint limits
(``limits`` L, a hinge on the box of ``ArmJoints.bounds``) and self-contact (``self_contact``, the
scene check's self pairs through ``StateSpace.collision_cost``'s ``self_eps``). Each gradient
matches central finite differences (float64); the limits term is zero inside the box; with q1
off its limits the guided sampler stays equivariant under base turns, and where a turn pushes q1
past its limit the world's limit is the one obeyed (negative control: the limits read on the
base-yaw frame's shifted q1 let the world's q1 leave the box)."""
import numpy as np
import pytest
import torch

pytest.importorskip("pytorch_kinematics")

from lit_symplan.geometry.spaces import SE3Poses, space_named  # noqa: E402
from lit_symplan.objectives import FlowMatching  # noqa: E402
from lit_symplan.objectives.guidance import CollisionGuidance, check_guidance  # noqa: E402
from tests.objectives.test_guidance_spaces import finite_differences, scene_of  # noqa: E402

ARM = space_named("panda")


def wide_path(rng, n=6):
    """(1, n, 7) joint path with interior waypoints past an upper and a lower limit of q1-q5; q6, q7
    stay inside (the wrist's self term is a table over their box, constant beyond it)."""
    lo, hi = ARM.bounds()
    s, g = rng.uniform(lo + 0.2, hi - 0.2, size=(2, 7))
    x = s + np.linspace(0, 1, n)[:, None] * (g - s) + 0.05 * rng.normal(size=(n, 7))
    j, k = rng.choice(5, size=2, replace=False)
    x[1:3, j] = hi[j] + rng.uniform(0.05, 0.3, size=2)
    x[2:5, k] = lo[k] - rng.uniform(0.05, 0.3, size=3)
    return torch.as_tensor(x)[None]


@pytest.mark.parametrize("terms", [dict(limits=1.5), dict(self_contact=True),
                                   dict(limits=0.7, self_contact=True)], ids=["limits", "self", "both"])
def test_gradient_matches_finite_differences(terms):
    rng = np.random.default_rng(3)
    scene = scene_of(ARM)
    plain = CollisionGuidance(weight=1.0, margin=0.3)                       # wide: many terms active
    g = CollisionGuidance(weight=1.0, margin=0.3, **terms)
    for _ in range(2):
        x = wide_path(rng)
        assert g.value(x, scene, ARM)[0] > plain.value(x, scene, ARM)[0]     # the term is there
        grad = g.gradient_in(x, scene, ARM)
        assert not torch.equal(grad, plain.gradient_in(x, scene, ARM))
        assert torch.equal(grad[:, [0, -1]], torch.zeros_like(grad[:, [0, -1]]))
        fd = finite_differences(g, x, scene, ARM)
        err = float((fd - grad).abs().max())
        assert err < 1e-5 * max(1.0, float(grad.abs().max())), err


def test_limits_cost_is_the_hinge_on_the_shrunk_box_and_zero_inside():
    lo, hi = ARM.bounds()
    m = 0.05
    x = np.stack([lo + 0.5 * m, hi + 0.2, 0.5 * (lo + hi), lo - 0.1])       # (4, 7)
    c, g = ARM.limits_cost(x, m)
    np.testing.assert_allclose(c, [7 * 0.5 * m, 7 * (0.2 + m), 0.0, 7 * (0.1 + m)], rtol=1e-12)
    np.testing.assert_array_equal(g, np.stack([-np.ones(7), np.ones(7), np.zeros(7), -np.ones(7)]))
    # a path inside the box shrunk by the margin: the guided correction is the plain one, bit for bit
    rng = np.random.default_rng(4)
    s, e = rng.uniform(lo + 0.3, hi - 0.3, size=(2, 7))
    x = torch.as_tensor(s + np.linspace(0, 1, 10)[:, None] * (e - s))[None]
    scene = scene_of(ARM)
    on = CollisionGuidance(weight=1.0, margin=0.3, limits=5.0).correction(x, 0.0, scene, ARM)
    off = CollisionGuidance(weight=1.0, margin=0.3).correction(x, 0.0, scene, ARM)
    assert torch.equal(on, off)


def test_the_terms_need_a_space_that_has_them_and_bad_values_are_one_line_errors():
    with pytest.raises(ValueError, match="guidance limits need a space with joint limits"):
        check_guidance(CollisionGuidance(weight=1.0, limits=1.0), SE3Poses())
    with pytest.raises(ValueError, match="guidance limits need a space with joint limits"):
        check_guidance(CollisionGuidance(weight=1.0, limits=1.0))               # the point mass
    with pytest.raises(ValueError, match="guidance self-contact needs a robot that can touch itself"):
        check_guidance(CollisionGuidance(weight=1.0, self_contact=True), SE3Poses())
    assert check_guidance(CollisionGuidance(weight=1.0, limits=1.0, self_contact=True), ARM) is not None
    for kw, msg in [(dict(limits=-1.0), "guidance limits weight must be a finite number >= 0"),
                    (dict(limits_margin=float("nan")), "guidance limits margin must be a finite number >= 0"),
                    (dict(self_contact=1), "guidance self_contact must be True or False")]:
        with pytest.raises(ValueError, match=msg):
            CollisionGuidance(weight=1.0, **kw)


class FrameLimits(CollisionGuidance):
    """Wrong on purpose: the limits read on the base-yaw frame's q1 (q1 - theta, theta the ends' mean)."""

    def _limits(self, states, n, space):
        s = states.copy()
        s[..., 0] -= 0.5 * (states[:, :1, 0] + states[:, n - 1:n, 0])
        return super()._limits(s, n, space)


def ready_problem(q1, B=2, n=16, bulge=0.5):
    """Free ends at the ready pose with q1 = q1 (B,); the prior's interior bulges q1 by ``bulge``."""
    q = torch.zeros(B, 7, dtype=torch.float64)
    q[:, 3], q[:, 5] = -1.5, 1.5
    q[:, 0] = q1
    tau = torch.linspace(0, 1, n, dtype=torch.float64)
    x0 = q[:, None].repeat(1, n, 1)
    x0[..., 0] += bulge * torch.sin(np.pi * tau)[None]
    return x0, q


@pytest.mark.parametrize("guidance,world_limit_kept", [
    (CollisionGuidance(weight=1.0, margin=0.0, smoothing=0.0, final_steps=16, limits=1.0), True),
    (FrameLimits(weight=1.0, margin=0.0, smoothing=0.0, final_steps=16, limits=1.0), False)],
    ids=["world", "frame-q1"])
def test_a_limit_on_q1_is_the_worlds_and_breaks_the_turn_only_where_it_is_partial(guidance, world_limit_kept):
    """The base-yaw frame shifts q1 by -theta, so in frame coordinates q1's limits are [lower_1 -
    theta, upper_1 - theta]; the guidance reads world states, so a problem turned until its prior
    bulges past upper_1 is pulled back inside the world's box, and the turned sample of the unturned
    problem (which the limit did not touch) is not the turned problem's sample: the action is
    partial, and only there does the limits term break the equivariance."""
    pytest.importorskip("pybullet_data")
    from lit_symplan.frames.base_yaw import BaseYaw
    from tests.arm.test_base_yaw import toy_field, turned
    lo, hi = ARM.bounds()
    alpha = 0.6
    x0, q = ready_problem(torch.full((2,), hi[0] - 0.2 - alpha))
    from lit_symplan.benchmark.tabletop import make_tabletop_scenes
    scene = make_tabletop_scenes([250, 250]).to_torch()

    def field(x, t, sc, s_, g_):
        return 0.1 * BaseYaw().evaluate(toy_field, x, t, sc, s_, g_)

    fm = FlowMatching(steps=4)
    x = fm.sample(field, scene, q, q, x0=x0, guidance=guidance, space=ARM)
    x0_T, scene_T, s_T, g_T = turned(alpha, x0, scene, q, q)
    x_T = fm.sample(field, scene_T, s_T, g_T, x0=x0_T, guidance=guidance, space=ARM)
    assert float(x0_T[..., 0].max()) > hi[0] + 0.25                   # only the turned prior leaves the box
    assert float(x[..., 0].max()) < hi[0] - guidance.limits_margin
    theta = 0.5 * (s_T[:, 0] + g_T[:, 0])
    x_f = BaseYaw().to_frame(x_T, scene_T, s_T, g_T)[0]
    if world_limit_kept:
        assert float(x_T[..., 0].max()) <= hi[0]
        assert bool((x_f[..., 0] <= (hi[0] - theta)[:, None]).all())          # the frame's shifted limit
        assert float((x_T - turned(alpha, x, scene, q, q)[0]).abs().max()) > 0.1
    else:
        assert float(x_T[..., 0].max()) > hi[0] + 0.1                         # left the world's box


@pytest.mark.parametrize("terms", [dict(limits=2.0), dict(self_contact=True),
                                   dict(limits=2.0, self_contact=True)], ids=["limits", "self", "both"])
@pytest.mark.parametrize("alpha", [0.4, -0.4])
def test_guided_sampler_stays_equivariant_with_q1_off_its_limits(terms, alpha):
    """q1 well inside its limits before and after the turn, other joints pushed past theirs: the
    limits (and self) terms act, and the guided sampler is still exactly equivariant."""
    pytest.importorskip("pybullet_data")
    from lit_symplan.frames.base_yaw import BaseYaw
    from tests.arm.test_base_yaw import task, toy_field, turned
    lo, hi = ARM.bounds()
    x0, scene, s, g, _ = task(2)
    x0 = x0.clone()
    x0[:, 4:10, 3] = hi[3] + 0.15                       # q4 past its upper limit at interior waypoints
    x0[:, 4:10, 1] = lo[1] - 0.1                        # q2 past its lower limit

    def field(x, t, sc, s_, g_):
        return 0.1 * BaseYaw().evaluate(toy_field, x, t, sc, s_, g_)

    fm = FlowMatching(steps=3)
    guidance = CollisionGuidance(weight=0.5, margin=0.1, final_steps=2, **terms)
    x = fm.sample(field, scene, s, g, x0=x0, guidance=guidance, space=ARM)
    plain = fm.sample(field, scene, s, g, x0=x0, guidance=CollisionGuidance(weight=0.5, margin=0.1,
                                                                            final_steps=2), space=ARM)
    assert float((x - plain).abs().max()) > 1e-2                                # the terms did act
    x0_T, scene_T, s_T, g_T = turned(alpha, x0, scene, s, g)
    x_T = fm.sample(field, scene_T, s_T, g_T, x0=x0_T, guidance=guidance, space=ARM)
    for y in (x, x_T):                                   # q1 never near its limits: the term is off there
        assert float(y[..., 0].min()) > lo[0] + 0.1 and float(y[..., 0].max()) < hi[0] - 0.1
    err = float((x_T - turned(alpha, x, scene, s, g)[0]).abs().max())
    assert err < 1e-9, err


def test_evaluate_takes_the_flags_on_the_shipped_arm_checkpoint_and_records_them(tmp_path):
    """End to end (the planner checks the guidance against its own space, not R^3)."""
    import json

    from lit_symplan.cli.main import main as cli
    pytest.importorskip("pybullet_data")
    out = tmp_path / "guided"
    assert cli(["evaluate", "--ckpt", "arm_base_yaw_local_cpu", "--envs", "250", "--pairs", "1",
                "--samples", "2", "--steps", "2", "--no-floors", "--no-residual", "--no-progress",
                "--guidance-weight", "1", "--guidance-final-steps", "2", "--guidance-limits", "1",
                "--guidance-self-contact", "--out", str(out)]) == 0
    g = json.loads((out / "metrics.json").read_text())["config"]["guidance"]
    assert (g["limits"], g["limits_margin"], g["self_contact"]) == (1.0, 0.05, True)
