"""Flow matching and DDPM against closed forms (float64), on oracle fields for Dirac data."""

import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from lit_symplan.frames.equivariance import random_task
from lit_symplan.geometry.se3 import apply_points, random_rigid_motion
from lit_symplan.objectives import DDPM, FlowMatching, straight_line
from lit_symplan.objectives.prior import gaussian_prior


def problem(seed=0, B=3):
    task = random_task(torch.Generator().manual_seed(seed), batch=B)
    x1 = task["x"]                                                    # a "data" path, endpoints pinned
    return x1, task["scene"], task["start"], task["goal"]


class FMOracle:
    """The exact field for one data path x1: v(x, t) = (x1 - x) / (1 - t)."""
    def __init__(self, x1):
        self.x1, self.calls = x1, 0

    def __call__(self, x, t, scene, s, g):
        self.calls += 1
        return (self.x1 - x) / (1 - t)[:, None, None]


class DDPMOracle:
    """The exact v-prediction for one data path x1 under the DDPM forward process."""
    def __init__(self, obj: DDPM, x1):
        self.obj, self.x1, self.calls = obj, x1, 0

    def __call__(self, x, t, scene, s, g):
        self.calls += 1
        line = straight_line(s, g)
        y, y0 = (x - line) / self.obj.prior_std, (self.x1 - line) / self.obj.prior_std
        k = ((1 - t) * self.obj.T).round().long()
        a = self.obj.alpha_bar[k].to(x.dtype)[:, None, None]
        eps = (y - a.sqrt() * y0) / (1 - a).sqrt()
        return a.sqrt() * eps - (1 - a).sqrt() * y0


def test_prior_is_the_noisy_straight_line():
    s = torch.tensor([[-0.5, 0.1, 0.2]], dtype=torch.float64).expand(4000, 3)
    g = torch.tensor([[0.6, -0.3, 0.0]], dtype=torch.float64).expand(4000, 3)
    x0 = FlowMatching(prior_std=0.2).prior(s, g, torch.Generator().manual_seed(0))
    assert torch.equal(x0[:, 0], s) and torch.equal(x0[:, -1], g)
    noise = x0 - straight_line(s, g)
    assert noise[:, 1:-1].mean().abs() < 0.005
    assert abs(float(noise[:, 1:-1].std()) - 0.2) < 0.005
    cov = torch.cov(noise[:, 30].T)                                   # isotropic
    assert torch.allclose(cov, 0.04 * torch.eye(3, dtype=torch.float64), atol=0.004)


@given(seed=st.integers(0, 2**31 - 1))
def test_prior_is_equivariant(seed):
    """T prior(s, g) with the noise rotated = prior(T s, T g): the law is the same in every frame."""
    _, _, s, g = problem(seed)
    Q, tau = random_rigid_motion(torch.Generator().manual_seed(seed), (3,))
    x0 = gaussian_prior(s, g, 0.2, generator=torch.Generator().manual_seed(1))
    x0_T = gaussian_prior(apply_points(Q, tau, s), apply_points(Q, tau, g), 0.2,
                          generator=torch.Generator().manual_seed(1))
    noise, noise_T = x0 - straight_line(s, g), x0_T - straight_line(apply_points(Q, tau, s),
                                                                    apply_points(Q, tau, g))
    assert torch.allclose(apply_points(Q, tau, straight_line(s, g)),
                          straight_line(apply_points(Q, tau, s), apply_points(Q, tau, g)), atol=1e-12)
    assert torch.allclose(noise, noise_T,
                          atol=1e-12)   # same eps; its law N(0, sigma^2 I) is rotation-invariant


def test_fm_path_closed_form():
    x1, _, s, g = problem()
    x0 = FlowMatching().prior(s, g)
    t = torch.tensor([0.0, 0.3, 1.0], dtype=torch.float64)
    x_t, u = FlowMatching.sample_path(x0, x1, t)
    assert torch.equal(x_t[0], x0[0]) and torch.allclose(x_t[2], x1[2]) and torch.equal(u, x1 - x0)
    h = 1e-6
    xp, _ = FlowMatching.sample_path(x0, x1, t + h)
    assert torch.allclose((xp - x_t) / h, u, atol=1e-6)


@pytest.mark.parametrize("steps", [1, 3, 8])
def test_fm_euler_on_the_oracle_field_lands_on_the_data(steps):
    x1, scene, s, g = problem()
    oracle = FMOracle(x1)
    x = FlowMatching(steps=steps).sample(oracle, scene, s, g, generator=torch.Generator().manual_seed(0))
    assert oracle.calls == steps
    assert torch.allclose(x, x1, atol=1e-12)
    assert torch.equal(x[:, 0], s) and torch.equal(x[:, -1], g)


def test_fm_loss_is_zero_on_the_oracle_and_positive_otherwise():
    x1, scene, s, g = problem()
    batch = {"paths": x1, "start": s, "goal": g, "scene": scene}
    fm = FlowMatching()
    assert float(fm.loss(FMOracle(x1), batch)) < 1e-20
    assert float(fm.loss(lambda x, t, *a: torch.zeros_like(x), batch)) > 1e-3


def test_training_times_uniform_by_default_and_logit_normal_on_request():
    """Uniform is the paper's draw, bit for bit (torch.rand on the same generator); logit-normal
    has logit(t) ~ N(mean, std^2) and keeps every t inside (0, 1)."""
    fm = FlowMatching()
    assert torch.equal(fm.sample_times(50, torch.float64, torch.Generator().manual_seed(3)),
                       torch.rand(50, generator=torch.Generator().manual_seed(3), dtype=torch.float64))
    ln = FlowMatching(time_sampling="logit_normal", logit_mean=0.5, logit_std=0.8)
    t = ln.sample_times(20000, torch.float64, torch.Generator().manual_seed(0))
    assert 0 < float(t.min()) and float(t.max()) < 1
    u = torch.logit(t)
    assert abs(float(u.mean()) - 0.5) < 0.03 and abs(float(u.std()) - 0.8) < 0.03
    assert float(((t > 0.25) & (t < 0.75)).double().mean()) > 0.6          # uniform gives 0.5
    x1, scene, s, g = problem()
    batch = {"paths": x1, "start": s, "goal": g, "scene": scene}
    assert float(ln.loss(FMOracle(x1), batch)) < 1e-20                    # still the same objective
    assert "logit_normal" in repr(ln) and "time_sampling" not in repr(fm)


def test_ddpm_schedule():
    d = DDPM(steps=8)
    a = d.alpha_bar
    assert a[0] == 1 and a[-1] == 0 and bool((a[1:] <= a[:-1]).all())
    ks = d.schedule(8)
    assert ks[0] == 1000 and ks[-1] == 0 and len(ks) == 9


@pytest.mark.parametrize("steps", [1, 4, 8])
def test_ddim_on_the_oracle_lands_on_the_data(steps):
    x1, scene, s, g = problem()
    d = DDPM(steps=steps)
    oracle = DDPMOracle(d, x1)
    x = d.sample(oracle, scene, s, g, generator=torch.Generator().manual_seed(0))
    assert oracle.calls == steps                       # matched network evaluations
    assert torch.allclose(x, x1, atol=1e-9)
    assert torch.equal(x[:, 0], s) and torch.equal(x[:, -1], g)


def test_ddpm_sample_path_and_loss():
    x1, scene, s, g = problem()
    d = DDPM()
    x0 = d.prior(s, g, torch.Generator().manual_seed(0))
    x_T, _ = d.sample_path(x0, x1, torch.zeros(3, dtype=torch.float64))
    x_0, _ = d.sample_path(x0, x1, torch.ones(3, dtype=torch.float64))
    assert torch.allclose(x_T, x0, atol=1e-12) and torch.allclose(x_0, x1, atol=1e-12)
    batch = {"paths": x1, "start": s, "goal": g, "scene": scene}
    assert float(d.loss(DDPMOracle(d, x1), batch)) < 1e-18
    assert float(d.loss(lambda x, t, *a: torch.zeros_like(x), batch)) > 1e-3


@pytest.mark.parametrize("objective", [FlowMatching(steps=3), DDPM(steps=3), DDPM(steps=3, eta=1.0)])
def test_endpoints_pinned_for_any_field(objective):
    _, scene, s, g = problem()
    x = objective.sample(lambda x, t, *a: torch.randn_like(x), scene, s, g)
    assert x.shape == (3, 64, 3)
    assert torch.equal(x[:, 0], s) and torch.equal(x[:, -1], g)


def test_bad_arguments_are_errors():
    for bad in (lambda: FlowMatching(steps=0), lambda: FlowMatching(prior_std=0), lambda: DDPM(steps=2000),
                lambda: DDPM(eta=2.0), lambda: FlowMatching().sample(None, None, None, None, steps=1.5),
                lambda: FlowMatching(time_sampling="beta"), lambda: FlowMatching(logit_std=0)):
        with pytest.raises(ValueError):
            bad()


def test_clearance_weighting_closed_form_and_off_by_default():
    """alpha = 0 is the paper's loss bit for bit; alpha > 0 weighs each interior waypoint by
    1 + alpha exp(-d(x1)_+ / sigma), normalised by the weights' sum (checked against the formula)."""
    from lit_symplan.geometry.sdf import sdf
    from lit_symplan.objectives.prior import interior_mask
    x1, scene, s, g = problem(seed=4, B=4)
    batch = {"paths": x1, "start": s, "goal": g, "scene": scene}
    zero = lambda x, t, *a: torch.zeros_like(x)                          # noqa: E731
    plain, weighted = FlowMatching(prior_modes=4), FlowMatching(prior_modes=4, clearance_weight=3.0,
                                                                 clearance_scale=0.1)
    loss = lambda fm: fm.loss(zero, batch, generator=torch.Generator().manual_seed(9))   # noqa: E731
    assert torch.equal(loss(plain), loss(FlowMatching(prior_modes=4, clearance_weight=0.0)))
    gen = torch.Generator().manual_seed(9)
    x0 = weighted.prior(s, g, gen)
    weighted.sample_times(x1.shape[0], x1.dtype, gen)                     # the same draws, in order
    d = sdf(x1, scene)                                                    # the torch reference
    w = (1 + 3.0 * torch.exp(-d.clamp(min=0) / 0.1))[..., None]
    w = interior_mask(x1.shape[1], x1.dtype, x1.device) * w
    expect = ((x1 - x0) ** 2 * w).sum() / (w.sum() * 3)
    assert float(loss(weighted)) == pytest.approx(float(expect), rel=1e-5)
    assert float(loss(weighted)) != pytest.approx(float(loss(plain)), rel=1e-3)   # control: it moved
    assert "clearance_weight=3.0" in repr(weighted) and "clearance" not in repr(plain)


def test_clearance_weights_peak_inside_obstacles_and_are_refused_for_poses():
    from lit_symplan.objectives.weighting import clearance_weights
    x1, scene, *_ = problem(seed=4, B=2)
    w = clearance_weights(x1, scene, 2.0, 0.05)
    assert w.shape == (*x1.shape[:2], 1) and float(w.min()) >= 1.0 and float(w.max()) <= 3.0
    assert bool((scene.sphere_count > 0).all())
    inside = scene.sphere_centers[:, :1]                          # a sphere's centre: d < 0, full weight
    assert torch.allclose(clearance_weights(inside, scene, 2.0, 0.05), torch.tensor(3.0, dtype=inside.dtype))
    far = torch.full((2, 1, 3), 50.0, dtype=x1.dtype)             # far outside: weight -> 1
    assert torch.allclose(clearance_weights(far, scene, 2.0, 0.05), torch.tensor(1.0, dtype=x1.dtype))
    with pytest.raises(ValueError, match="point-mass paths"):
        clearance_weights(torch.zeros(2, 64, 7), scene, 2.0, 0.05)
    for bad in (dict(clearance_weight=-1.0), dict(clearance_scale=0.0)):
        with pytest.raises(ValueError, match="clearance_"):
            FlowMatching(**bad)
