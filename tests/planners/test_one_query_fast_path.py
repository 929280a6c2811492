"""The batch-1 fast path plans the same paths as the code it replaced.

What changed for one query at a time: a few paths or sdf points are checked on the calling
thread (``geometry.compiled``'s serial twins of the parallel kernels), the trunk's dilated
convolutions of a few rows are one matrix product (``models.rows.IM2COL_ROWS``), a few rows run
the fused network (``models.fused_tcn``) instead of the torch forward, the hybrid no
longer has its sampler check the endpoints again (its own dense check has), ``Planner`` and
the hybrid convert a scene once while the next query's scene is bit-identical
(``scene_memo.LastScene``; the hybrid's ``SceneForms`` once a query), and ``Planner.sample`` of one
query runs the fused kernels with numpy glue (``Planner._sample_one``).
The reference is the previous behaviour, switched back on in the same process."""
import numpy as np
import pytest
import torch

import lit_symplan.models.rows as rows_module
from lit_symplan.benchmark import heldout_problems, make_scene, make_scenes
from lit_symplan.geometry import compiled
from lit_symplan.geometry.compiled import batched_scene_arrays
from lit_symplan.presets import shipped_checkpoint


def _paths(rng, B):
    return rng.uniform(-0.95, 0.95, size=(B, 64, 3))


@pytest.mark.parametrize("B", [1, 2, 3, 5, 9])
def test_serial_and_parallel_kernels_agree_bit_for_bit(B):
    rng = np.random.default_rng(B)
    scenes = make_scenes([250, 251, 252])
    arrs = batched_scene_arrays(scenes)
    P = _paths(rng, B)
    env = rng.integers(0, 3, size=B).astype(np.int64)
    a = compiled._paths_min_sdf_multi_serial(P, env, 0.01, *arrs)
    b = compiled._paths_min_sdf_multi_parallel(P, env, 0.01, *arrs)
    assert np.array_equal(a, b) and np.array_equal(compiled.paths_min_sdf_multi(P, env, 0.01, *arrs), b)
    rows = np.ascontiguousarray(P[:3, :7])                     # up to 3 rows of 7 points, one scene each
    sub = tuple(x[:rows.shape[0]] for x in arrs)
    d1, g1 = compiled._sdf_grad_rows_serial(rows, *sub)
    d2, g2 = compiled._sdf_grad_rows_parallel(rows, *sub)
    assert np.array_equal(d1, d2) and np.array_equal(g1, g2)
    # negative control: the comparison sees a path moved by a millimetre
    moved = P.copy()
    moved[0] += 1e-3
    assert not np.array_equal(compiled._paths_min_sdf_multi_serial(moved, env, 0.01, *arrs), b)


class _AsBefore:
    """The planner as the hybrid called it before: endpoints checked by the sampler too, and the
    scene validated and converted at every call."""

    def __init__(self, planner):
        self.planner = planner
        self.space, self.planning_defaults = planner.space, planner.planning_defaults
        self.objective = planner.objective

    def sample(self, scene, start, goal, num_samples, steps, generator=None, **kw):
        from lit_symplan.scene_memo import LastScene
        self.planner._last_scene = LastScene()
        return self.planner.sample(scene, start, goal, num_samples=num_samples, steps=steps,
                                   generator=generator, **kw)


@pytest.mark.slow
def test_the_hybrid_plans_the_same_paths_as_before(monkeypatch):
    import lit_symplan.planner as planner_module
    from lit_symplan import Planner
    from lit_symplan.planners.hybrid import Hybrid
    planner = Planner.from_checkpoint(shipped_checkpoint("fast_cpu"))
    fast, before = Hybrid(planner), Hybrid(_AsBefore(planner))
    assert fast._ends_checked_twice and not before._ends_checked_twice
    problems = heldout_problems(envs=[250, 251, 252], pairs=4)
    scenes = {e: make_scene(e) for e in (250, 251, 252)}
    routes = []
    real = planner_module.sample_arrays
    monkeypatch.setattr(planner_module, "sample_arrays", lambda *a: routes.append(1) or real(*a))
    got = []
    for q, p in enumerate(problems):
        got.append(fast.plan(scenes[p.env_index], p.start, p.goal, np.random.default_rng([0, q])))
    assert planner._last_scene.hits == len(problems) - 3          # one validation per scene
    assert fast._forms.hits == len(problems) - 3                  # one look-up a query, one build a scene
    assert len(routes) == len(problems)                           # every query by the one-query route
    monkeypatch.setattr(compiled, "SERIAL_PATHS", 0)               # every check on numba's threads
    monkeypatch.setattr(compiled, "SERIAL_POINTS", 0)
    monkeypatch.setattr(rows_module, "IM2COL_ROWS", 0)             # every dilated conv on oneDNN's kernel
    monkeypatch.setattr(planner.field.network, "fused_rows", 0)    # the torch forward, not the fused one
    stages = set()
    for q, p in enumerate(problems):
        ref = before.plan(scenes[p.env_index], p.start, p.goal, np.random.default_rng([0, q]))
        assert got[q].info["stage"] == ref.info["stage"]
        np.testing.assert_allclose(got[q].path, ref.path, rtol=0, atol=1e-5)
        stages.add(ref.info["stage"])
    assert len(stages) >= 2                       # the learned stage and a repair or fallback were seen


def test_a_scene_edited_in_place_is_validated_again():
    from lit_symplan import Planner
    planner = Planner.from_checkpoint(shipped_checkpoint("fast_cpu"))
    p = heldout_problems(envs=[250], pairs=1)[0]
    scene = make_scene(250)
    kw = dict(num_samples=1, steps=1, check_endpoints=False)
    a = planner.sample(scene, p.start, p.goal, generator=torch.Generator().manual_seed(0), **kw)
    b = planner.sample(scene, p.start, p.goal, generator=torch.Generator().manual_seed(0), **kw)
    assert planner._last_scene.hits == 1 and torch.equal(a, b)
    scene.sphere_radii[0] = np.nan                # in place: the memo must not hand back the old scene
    with pytest.raises(ValueError, match="sphere_radii"):
        planner.sample(scene, p.start, p.goal, generator=torch.Generator().manual_seed(0), **kw)
    assert planner._last_scene.hits == 1


def test_the_planners_placement_follows_a_cast_and_a_new_parameter():
    from lit_symplan import Planner
    planner = Planner.from_checkpoint(shipped_checkpoint("fast_cpu"))
    p = heldout_problems(envs=[250], pairs=1)[0]
    scene = make_scene(250)
    kw = dict(num_samples=1, steps=1, check_endpoints=False)
    assert planner.sample(scene, p.start, p.goal, **kw).dtype == torch.float64   # float64 ends: float64 out
    assert planner.dtype == torch.float32
    planner.double()                              # in place: the same parameters, another dtype
    assert planner.dtype == torch.float64
    planner.sample(scene, p.start, p.goal, **kw)
    first = next(planner.field.parameters())
    owner = next(m for m in planner.field.modules() if any(q is first for q in m.parameters(recurse=False)))
    name = next(n for n, q in owner.named_parameters(recurse=False) if q is first)
    setattr(owner, name, torch.nn.Parameter(first.detach().float()))           # a new first parameter
    assert planner.dtype == torch.float32


def test_the_one_query_route_refuses_what_the_general_route_refuses():
    """``Planner._sample_one`` hands every input it does not take to the general route, which
    raises its own error: the same error whichever route is switched on; the valid query is taken
    (counted) and its samples equal the general route's bit for bit, check_endpoints included."""
    import lit_symplan.planner as planner_module
    from lit_symplan import Planner
    planner = Planner.from_checkpoint(shipped_checkpoint("fast_cpu"))
    p = heldout_problems(envs=[250], pairs=1)[0]
    scene = make_scene(250)
    free_far = np.array([0.9, 0.9, 0.9])
    blocked = scene.sphere_centers[0]                               # inside an obstacle
    cases = [(p.start, p.goal, True), (p.start, p.goal, False), (p.start.astype(np.float32), p.goal, False),
             (np.array([1.2, 0.0, 0.0]), p.goal, False),                # outside the workspace
             (np.array([np.nan, 0.0, 0.0]), p.goal, False), (p.start, p.start, False),   # NaN, degenerate
             (p.start[:2], p.goal, False), (blocked, free_far, True),
             (p.start, np.array([1e39, 0, 0]), False)]
    taken = []
    real = planner_module.sample_arrays

    def counted(*a):
        taken.append(1)
        return real(*a)

    planner_module.sample_arrays = counted
    try:
        for start, goal, ends in cases:
            out = []
            for route in (True, False):
                planner.one_query_route = route
                try:
                    gen = torch.Generator().manual_seed(3)
                    out.append(planner.sample(scene, start, goal, num_samples=2, steps=1,
                                              check_endpoints=ends, generator=gen))
                except ValueError as e:
                    out.append(str(e))
            planner.one_query_route = True
            assert type(out[0]) is type(out[1])
            if isinstance(out[0], str):
                assert out[0] == out[1]
            else:
                assert out[0].dtype == out[1].dtype and torch.equal(out[0], out[1])
    finally:
        planner_module.sample_arrays = real
    assert len(taken) == 3                                        # the three valid queries


@pytest.mark.parametrize("bits", [np.random.PCG64, np.random.PCG64DXSM, np.random.MT19937, np.random.Philox,
                                  np.random.SFC64])
def test_the_fallbacks_rng_snapshot_draws_what_a_deep_copy_draws(bits):
    """The hybrid keeps the query's rng for its fallback as a state snapshot (``_RngBefore``),
    rebuilt only when it falls back: the same draws as ``copy.deepcopy`` of the rng taken at the
    same point, independent of the original afterwards."""
    import copy

    from lit_symplan.planners.hybrid import _RngBefore
    rng = np.random.Generator(bits(7))
    rng.normal(size=3)
    rng.integers(0, 5, size=3)                   # a PCG64's buffered 32-bit half is state too
    snap, ref = _RngBefore(rng), copy.deepcopy(rng)
    rng.integers(0, 2**63 - 1)                   # the learned stage's draw, after the snapshot
    got = snap.generator()
    assert np.array_equal(got.integers(0, 2**31, 20), ref.integers(0, 2**31, 20))
    assert np.array_equal(got.random(5), ref.random(5))
    assert not np.array_equal(snap.generator().random(5), rng.random(5))      # not the original's stream


def test_the_hybrids_chomps_skip_the_objective_and_run_the_same_iterates():
    """The hybrid reads no CHOMP objective, so its repair and polish evaluate none
    (``objective_ends=False``): the same iterates, free flag and count as with the objective's two
    evaluations, NaN where they were."""
    import copy

    from lit_symplan import Planner
    from lit_symplan.planners import CHOMP, Hybrid
    h = Hybrid(Planner.from_checkpoint(shipped_checkpoint("fast_cpu")))
    assert h.repair.objective_ends is False and h.polish.objective_ends is False
    p = heldout_problems(envs=[252], pairs=5)[4]                  # a sample that collides
    q = h.query(make_scene(252), p.start, p.goal)
    x = h.learned(q, np.random.default_rng([0, 24]))[0]
    polish_with = copy.copy(h.polish)
    polish_with.objective_ends = True
    for on, off in ((CHOMP(), CHOMP(objective_ends=False)), (polish_with, h.polish)):
        a, b = on.optimize(x, q.arrays), off.optimize(x, q.arrays)
        np.testing.assert_array_equal(a.path, b.path)
        assert (a.free, a.iters) == (b.free, b.iters)
        assert np.isfinite(a.objective[[0, -1]]).all() and np.isnan(b.objective).all()
    tracked = CHOMP(objective_ends=False).optimize(x, q.arrays, track=True)    # tracking still records
    assert np.isfinite(tracked.objective).all()
