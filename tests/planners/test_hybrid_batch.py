"""Hybrid.plan_batch: the learned stage of many queries in one batched sampler call, every later
stage per query exactly as in plan; and the interleaved comparison's blocks."""

import numpy as np
import pytest
import torch
from helpers import blocked_problems, point_in_collision, reference_clearance

from lit_symplan.eval.planner_comparison import evaluate_interleaved
from lit_symplan.planners import Hybrid, RRTConnect


class BatchedFixedPaths:
    """A sampler stand-in with sample_batch: each query gets the same straight-ish paths, so what
    the hybrid returns cannot depend on the batching; it records how it was called."""

    def __init__(self, heights=(0.0, 0.03, -0.05)):
        self.heights = heights
        self.calls = []

    def _paths(self, start, goal, k):
        t = np.linspace(0, 1, 64)[:, None]
        out = []
        for i in range(k):
            x = start + t * (goal - start)
            x[:, 2] += self.heights[i % len(self.heights)] * np.sin(np.pi * t[:, 0])
            out.append(x)
        return np.stack(out)

    def sample(self, scene, start, goal, num_samples=20, steps=8, generator=None, **kw):
        self.calls.append(("sample", 1))
        return torch.as_tensor(self._paths(np.asarray(start), np.asarray(goal), num_samples))

    def sample_batch(self, scenes, start, goal, num_samples=20, steps=8, generator=None, **kw):
        self.calls.append(("sample_batch", len(start)))
        return torch.as_tensor(np.stack([self._paths(s, g, num_samples) for s, g in zip(start, goal)]))


def test_plan_batch_is_plan_after_one_batched_sampling_call():
    probs = blocked_problems(4)
    scenes = [s for s, _ in probs]
    starts = np.stack([p.start for _, p in probs])
    goals = np.stack([p.goal for _, p in probs])
    batched = BatchedFixedPaths()
    h = Hybrid(batched, samples=3, steps=2)
    got = h.plan_batch(scenes, starts, goals, [np.random.default_rng([0, q]) for q in range(4)])
    assert batched.calls == [("sample_batch", 4)]                 # one network call for the block
    one = BatchedFixedPaths()
    ref = [Hybrid(one, samples=3, steps=2).plan(s, a, b, np.random.default_rng([0, q]))
           for q, (s, a, b) in enumerate(zip(scenes, starts, goals))]
    assert one.calls == [("sample", 1)] * 4                         # the control: a call a query
    for g, r, s in zip(got, ref, scenes):
        assert g.success and reference_clearance(g.path, s) >= 0
        assert np.array_equal(g.path, r.path) and g.info["stage"] == r.info["stage"]
        assert g.info["repairs"] == r.info["repairs"] and g.info["batch"] == 4
        assert g.seconds > 0 and g.seconds >= sum(g.info["stage_seconds"].values()) * 0.999


def test_a_query_in_collision_fails_alone_and_the_rest_are_sampled_together():
    probs = blocked_problems(3)
    scenes = [s for s, _ in probs]
    starts = np.stack([p.start for _, p in probs])
    goals = np.stack([p.goal for _, p in probs])
    starts[1] = point_in_collision(scenes[1])
    s = BatchedFixedPaths()
    got = Hybrid(s, samples=2).plan_batch(scenes, starts, goals, [np.random.default_rng(q) for q in range(3)])
    assert s.calls == [("sample_batch", 2)]
    assert not got[1].success and got[1].reason == "start in collision" and got[1].path is None
    assert got[0].success and got[2].success and got[0].info["batch"] == 2


def test_a_sampler_without_sample_batch_plans_one_by_one_and_bad_input_is_named():
    from test_hybrid import FixedPaths, arc
    (scene, p), = blocked_problems(1)
    s = FixedPaths([arc(0.0)])
    h = Hybrid(s, samples=2)
    res = h.plan_batch([scene, scene], np.stack([p.start] * 2), np.stack([p.goal] * 2),
                       [np.random.default_rng(0), np.random.default_rng(1)])
    assert len(s.calls) == 2 and all(r.success for r in res)
    with pytest.raises(ValueError, match="one scene, start, goal and rng per query"):
        h.plan_batch([scene], np.stack([p.start] * 2), np.stack([p.goal] * 2), [np.random.default_rng(0)])


def test_the_untrained_planner_in_blocks_solves_every_query_and_repeats_itself():
    from lit_symplan import Planner
    torch.manual_seed(0)
    planner = Planner.from_config("configs/cells/reduced.yaml", "configs/scale/tiny.yaml")
    h = Hybrid(planner, samples=3, steps=2)
    probs = blocked_problems(3)
    args = ([s for s, _ in probs], np.stack([p.start for _, p in probs]),
            np.stack([p.goal for _, p in probs]))
    a = h.plan_batch(*args, [np.random.default_rng([0, q]) for q in range(3)])
    b = h.plan_batch(*args, [np.random.default_rng([0, q]) for q in range(3)])
    for x, y, (scene, _) in zip(a, b, probs):
        assert x.success and reference_clearance(x.path, scene) >= 0
        assert np.array_equal(x.path, y.path) and x.info["stage"] == y.info["stage"]


def test_interleaved_blocks_keep_every_path_and_bill_the_hybrid_its_share():
    from lit_symplan.eval.protocol import problem_set
    probs, scenes = problem_set(envs=[250, 251], pairs=3)
    planners = {"hybrid": Hybrid(BatchedFixedPaths(), samples=3, steps=2), "rrt_connect": RRTConnect()}
    one = evaluate_interleaved(planners, probs, scenes, progress=False, warmup=False)
    planners["hybrid"].sampler.calls.clear()
    blocks = evaluate_interleaved(planners, probs, scenes, progress=False, warmup=False, batch=4)
    assert planners["hybrid"].sampler.calls == [("sample_batch", 4), ("sample_batch", 2)]
    for n in planners:                     # a fixed sampler and per-query rngs: the same paths
        assert np.array_equal(one[n][0]["samples"], blocks[n][0]["samples"]), n
        assert np.array_equal(one[n][0]["free"], blocks[n][0]["free"]), n
    assert [i["batch"] for i in blocks["hybrid"][1]] == [4] * 4 + [2] * 2
    assert "batch" not in blocks["rrt_connect"][1][0]
    assert "blocks of 4 queries" in str(blocks["hybrid"][0]["device"])
    with pytest.raises(ValueError, match="batch must be"):
        evaluate_interleaved(planners, probs, scenes, progress=False, batch=0)
