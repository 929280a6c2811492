"""RRT-Connect restarts in the shared OMPL path (``common.rrt_waypoints``): a failed solve is retried
from fresh trees with the next seed drawn from the query's rng, so a query solved at attempt k ends
identically whatever the number of attempts allowed."""
import time
from types import SimpleNamespace

import numpy as np
import pytest

from lit_symplan.constants import N_WAYPOINTS
from lit_symplan.planners.common import rrt_waypoints
from lit_symplan.planners.ompl_rrt import check_attempts
from lit_symplan.planners.resample import resample_uniform


class FailingContext:
    """ctx.solve that fails the first ``fails`` calls, then returns a 3-vertex polyline; records seeds."""

    def __init__(self, fails: int):
        self.fails, self.seeds = fails, []

    def solve(self, start, goal, seed, *_):
        self.seeds.append(seed)
        if len(self.seeds) <= self.fails:
            return None, "Approximate solution"
        return np.stack([start, (start + goal) / 2 + 0.1, goal]), "Exact solution"


def plan(fails: int, attempts: int, seed: int = 3):
    planner = SimpleNamespace(max_iterations=10, timeout=1.0, range=None, shortcut_rounds=1,
                              attempts=attempts)
    ctx, info = FailingContext(fails), {}
    start, goal = np.zeros(3), np.ones(3)
    x, failed = rrt_waypoints(ctx, start, goal, np.random.default_rng(seed), planner,
                              lambda X: resample_uniform(X, N_WAYPOINTS, keep_vertices=True), info,
                              time.perf_counter())
    return x, failed, ctx.seeds, info


def test_a_failed_solve_is_restarted_with_the_next_seed_of_the_querys_rng():
    x, failed, seeds, info = plan(fails=2, attempts=4)
    assert failed is None and x.shape == (N_WAYPOINTS, 3) and info["attempts"] == 3
    rng = np.random.default_rng(3)
    assert seeds == [int(rng.integers(1, 2**31 - 1)) for _ in range(3)]     # one draw per attempt


def test_more_attempts_leave_a_query_solved_earlier_unchanged():
    x1, _, seeds1, _ = plan(fails=0, attempts=1)
    x4, _, seeds4, info = plan(fails=0, attempts=4)
    assert np.array_equal(x1, x4) and seeds1 == seeds4 and info["attempts"] == 1


def test_running_out_of_attempts_says_how_many_were_made():
    x, failed, seeds, info = plan(fails=5, attempts=3)
    assert x is None and not failed.success and len(seeds) == 3
    assert failed.reason == "no exact solution (Approximate solution) in 3 attempts"
    assert failed.info["attempts"] == 3
    _, one, _, _ = plan(fails=5, attempts=1)
    assert one.reason == "no exact solution (Approximate solution)"       # the message of a single try


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_attempts_must_be_a_positive_integer(bad):
    with pytest.raises(ValueError, match="attempts must be an integer >= 1"):
        check_attempts(bad)
