"""RRT-Connect restarts in the shared OMPL path (``common.rrt_waypoints``): a failed solve is retried
from fresh trees with the next seed drawn from the query's rng, so a query solved at attempt k ends
identically whatever the number of attempts allowed."""
import time
from types import SimpleNamespace

import numpy as np
import pytest

from lit_symplan.constants import N_WAYPOINTS
from lit_symplan.planners.common import rrt_waypoints
from lit_symplan.planners.ompl_rrt import check_attempts, check_escalation
from lit_symplan.planners.resample import resample_uniform


class FailingContext:
    """ctx.solve that fails the first ``fails`` calls, then returns a 3-vertex polyline; records seeds."""

    def __init__(self, fails: int):
        self.fails, self.seeds, self.calls = fails, [], []

    def solve(self, start, goal, seed, max_iterations, timeout, range_, rounds, planner="RRTConnect"):
        self.seeds.append(seed)
        self.calls.append((planner, max_iterations, range_))
        if len(self.seeds) <= self.fails:
            return None, "Approximate solution"
        return np.stack([start, (start + goal) / 2 + 0.1, goal]), "Exact solution"


def plan(fails: int, attempts: int, seed: int = 3, escalation=()):
    planner = SimpleNamespace(max_iterations=10, timeout=1.0, range=None, shortcut_rounds=1,
                              attempts=attempts, escalation=check_escalation(escalation))
    ctx, info = FailingContext(fails), {}
    start, goal = np.zeros(3), np.ones(3)
    x, failed = rrt_waypoints(ctx, start, goal, np.random.default_rng(seed), planner,
                              lambda X: resample_uniform(X, N_WAYPOINTS, keep_vertices=True), info,
                              time.perf_counter())
    info["calls"] = ctx.calls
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


ESCALATE = (("BKPIECE1", 50, 0.3), ("BITstar", 70, None))


def test_the_escalation_runs_after_every_attempt_failed_each_step_once_in_order():
    x, failed, seeds, info = plan(fails=3, attempts=2, escalation=ESCALATE)
    assert failed is None and info["attempts"] == 4 and info["planner"] == "BITstar"
    assert info["calls"] == [("RRTConnect", 10, None)] * 2 + list(ESCALATE)
    rng = np.random.default_rng(3)
    assert seeds == [int(rng.integers(1, 2**31 - 1)) for _ in range(4)]     # the same draws, continued
    _, failed, _, info = plan(fails=9, attempts=2, escalation=ESCALATE)
    assert failed.reason == "no exact solution (Approximate solution) in 4 attempts"
    assert len(info["calls"]) == 4


def test_an_escalation_leaves_a_query_the_attempts_solve_unchanged():
    x1, _, seeds1, info1 = plan(fails=1, attempts=2)
    x2, _, seeds2, info2 = plan(fails=1, attempts=2, escalation=ESCALATE)
    assert np.array_equal(x1, x2) and seeds1 == seeds2 and info2["planner"] == "RRTConnect"
    assert "planner" not in info1                     # said only where there was an escalation


@pytest.mark.parametrize("bad, match", [
    ("BKPIECE1", "a sequence"), ([("PRM", 10, None)], "planner must be one of"),
    ([("BKPIECE1", 0, 0.3)], "max_iterations must be an integer"), ([("BKPIECE1", 10)], "is \\(planner"),
    ([("BKPIECE1", 10, -1.0)], "range must be"), ([("BKPIECE1", 10, float("nan"))], "range must be")])
def test_a_bad_escalation_is_refused_in_one_line(bad, match):
    with pytest.raises(ValueError, match=match):
        check_escalation(bad)
