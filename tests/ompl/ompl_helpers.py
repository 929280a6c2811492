"""Stand-ins and set-ups for the OMPL planner's tests: a sampler of bent geodesics in any of our
state spaces (some free, some not, so each stage happens), the held-out problems of a space,
and an OMPL problem on a SimpleSetup."""
import numpy as np
import pytest
import torch

from lit_symplan.geometry.spaces import ArmJoints, Euclidean3, SE3Poses


def spaces():
    """The three spaces as pytest params, the arm skipped without the ``arm`` extra."""
    try:
        import pybullet_data  # noqa: F401
        import pytorch_kinematics  # noqa: F401
        arm = pytest.param(ArmJoints(), id="panda", marks=pytest.mark.slow)     # the arm's kernels compile
    except ImportError:
        arm = pytest.param(ArmJoints(), id="panda", marks=pytest.mark.skip(reason="needs the arm extra"))
    return [pytest.param(Euclidean3(), id="r3"), pytest.param(SE3Poses(), id="se3"), arm]


class BentGeodesics:
    """A sampler-shaped stand-in: num_samples geodesics from start to goal, each bent by
    amp * sin(pi t) along a random direction of the position (joint) coordinates, amp drawn in
    [0, max_amp) from the generator. Records its calls."""

    def __init__(self, space, max_amp: float = 0.6):
        self.space, self.max_amp, self.calls = space, max_amp, 0

    def sample(self, scene, start, goal, num_samples=20, steps=8, generator=None, **kw):
        self.calls += 1
        s = torch.as_tensor(np.asarray(start, np.float64))[None].expand(num_samples, -1)
        g = torch.as_tensor(np.asarray(goal, np.float64))[None].expand(num_samples, -1)
        x = self.space.geodesic(s, g, 64).clone()
        n = 7 if self.space.name == "panda" else 3
        d = torch.randn(num_samples, n, generator=generator, dtype=torch.float64)
        d = d / d.norm(dim=1, keepdim=True)
        amp = self.max_amp * torch.rand(num_samples, 1, generator=generator, dtype=torch.float64)
        bend = torch.sin(torch.pi * torch.linspace(0, 1, 64, dtype=torch.float64))[None, :, None]
        x[..., :n] = x[..., :n] + bend * (amp * d)[:, None, :]
        x[:, 0], x[:, -1] = s, g
        return x


def heldout(space, envs=(250,), pairs: int = 3):
    from lit_symplan.eval.protocol import problem_set
    return problem_set(list(envs), pairs, space=space)


def ompl_problem(space, scene, problem):
    """(SimpleSetup with our checks and the problem's ends, its checker)."""
    from lit_symplan.ompl.harness import problem_setup
    return problem_setup(space, scene, problem)


def iterations(n: int):
    """A termination condition that turns true at its (n+1)-th evaluation (a count, not a clock)."""
    from ompl import base as ob
    state = {"calls": 0}

    def done() -> bool:
        state["calls"] += 1
        return state["calls"] > n
    return ob.PlannerTerminationCondition(done), state


NEVER = 10**9
