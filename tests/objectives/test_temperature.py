"""Sampling temperature in the objectives: the prior's std times T, the same draws shrunk towards
the straight line; T = 1 is the trained prior bit for bit; bad temperatures are one-line errors.
The Planner and `evaluate --temperature`: tests/lightning/test_planner_temperature.py."""

import pytest
import torch

from lit_symplan.objectives import DDPM, FlowMatching
from lit_symplan.objectives.prior import straight_line


def ends(batch=4):
    s = torch.tensor([[-0.5, 0.1, 0.2]], dtype=torch.float64).expand(batch, 3).clone()
    return s, -s


@pytest.mark.parametrize("objective", [FlowMatching(prior_modes=8), FlowMatching(), DDPM(steps=4)],
                         ids=["fm-bridge", "fm-white", "ddpm"])
def test_temperature_scales_the_prior_draws(objective):
    s, g = ends()
    line = straight_line(s, g, 64)
    x1 = objective.prior(s, g, torch.Generator().manual_seed(1))
    xt = objective.prior(s, g, torch.Generator().manual_seed(1), temperature=0.4)
    assert float((x1 - line).abs().max()) > 1e-2                       # the noise is there
    assert torch.allclose(xt - line, 0.4 * (x1 - line), atol=1e-12)
    assert torch.equal(objective.prior(s, g, torch.Generator().manual_seed(1), temperature=1.0), x1)


@pytest.mark.parametrize("objective", [FlowMatching(steps=4, prior_modes=8), DDPM(steps=4)],
                         ids=["fm", "ddpm"])
def test_with_a_zero_field_the_sample_is_the_shrunk_prior(objective):
    """Flow matching's zero field leaves x0 where it is, so the sample is the scaled draw itself;
    DDIM's zero prediction is not a zero update, so there the check is only that T changes it."""
    s, g = ends()

    def zero(x, t, *args):
        return torch.zeros_like(x)

    def draw(T):
        return objective.sample(zero, None, s, g, generator=torch.Generator().manual_seed(2), temperature=T)

    if isinstance(objective, FlowMatching):
        line = straight_line(s, g, 64)
        assert torch.allclose(draw(0.5) - line, 0.5 * (draw(1.0) - line), atol=1e-12)
    else:
        assert not torch.equal(draw(0.5), draw(1.0))
    assert torch.equal(draw(0.5)[:, 0], s) and torch.equal(draw(0.5)[:, -1], g)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), True, "0.5"])
def test_bad_temperatures_are_one_line_errors(bad):
    s, g = ends()
    with pytest.raises(ValueError) as exc:
        FlowMatching().sample(lambda x, t, *a: torch.zeros_like(x), None, s, g, temperature=bad)
    assert "temperature must be a finite number > 0" in str(exc.value) and "\n" not in str(exc.value)


def test_temperature_with_a_given_x0_is_refused():
    s, g = ends()
    fm = FlowMatching(steps=2)
    x0 = fm.prior(s, g, torch.Generator().manual_seed(0))

    def zero(x, t, *args):
        return torch.zeros_like(x)

    with pytest.raises(ValueError, match="x0 was given"):
        fm.sample(zero, None, s, g, x0=x0, temperature=0.5)
    same = fm.sample(zero, None, s, g, x0=x0, temperature=1.0)
    assert torch.equal(same, fm.sample(zero, None, s, g, x0=x0))

