"""The hybrid's repair gives up early when it stalls (``Hybrid(repair_stall=...)``,
``CHOMP(stall_iters=...)``): where a repair's deepest penetration stops rising, CHOMP stops before
its 300 iterations, and the query falls back as it would have; a repair that succeeds late is
still made, the same path; off (0), CHOMP runs every iterate as before.

Fixtures: held-out queries of the shipped fast hybrid (one sample, so one repair a query) whose
repair fails and stalls (252/4, 254/4), fails without stalling (252/2) and succeeds after 155
iterations (253/3), with the learned stage seeded as the benchmarks seed it."""
import numpy as np
import pytest

from lit_symplan.benchmark import heldout_problems, make_scene
from lit_symplan.planners import CHOMP, Hybrid
from lit_symplan.planners.hybrid import REPAIR_STALL
from lit_symplan.presets import shipped_checkpoint

FIXTURES = {"stalls": [(252, 4), (254, 4)], "fails on": [(252, 2)], "late repair": [(253, 3)]}


@pytest.fixture(scope="module")
def hybrids():
    from lit_symplan import Planner
    planner = Planner.from_checkpoint(shipped_checkpoint("fast_cpu"))
    return Hybrid(planner), Hybrid(planner, repair_stall=0)


def _query(env, pair):
    p = heldout_problems(envs=[env], pairs=pair + 1)[pair]
    return make_scene(env), p.start, p.goal, np.random.default_rng([0, (env - 250) * 10 + pair])


def _repair_iterations(h, monkeypatch):
    """Record the iterations of every repair CHOMP run of hybrid h."""
    runs, real = [], h.repair.optimize

    def counted(*a, **k):
        r = real(*a, **k)
        runs.append((r.iters, r.free))
        return r

    monkeypatch.setattr(h.repair, "optimize", counted)
    return runs


@pytest.mark.slow
def test_a_stalled_repair_stops_early_and_falls_back_as_before(hybrids, monkeypatch):
    on, off = hybrids
    assert on.repair_stall == REPAIR_STALL and off.repair_stall == 0
    runs_on, runs_off = _repair_iterations(on, monkeypatch), _repair_iterations(off, monkeypatch)
    for env, pair in FIXTURES["stalls"]:
        scene, s, g, rng = _query(env, pair)
        a = on.plan(scene, s, g, rng)
        b = off.plan(*_query(env, pair))
        assert a.info["stage"] == b.info["stage"] == "fallback" and a.success
        assert (a.info["stalled"], b.info["stalled"]) == (1, 0)
        assert runs_on[-1][1] is False and REPAIR_STALL <= runs_on[-1][0] < on.repair.iters
        assert runs_off[-1] == (off.repair.iters, False)      # the full run fails too: nothing lost
        np.testing.assert_array_equal(a.path, b.path)          # the fallback saw the same rng


@pytest.mark.slow
def test_a_repair_that_does_not_stall_runs_to_the_end_and_a_late_repair_is_still_made(hybrids, monkeypatch):
    on, off = hybrids
    runs = _repair_iterations(on, monkeypatch)
    for env, pair in FIXTURES["fails on"]:                     # no stall: all 300 iterations, then fallback
        a = on.plan(*_query(env, pair))
        assert a.info["stage"] == "fallback" and a.info["stalled"] == 0
        assert runs[-1] == (on.repair.iters, False)
    for env, pair in FIXTURES["late repair"]:
        a, b = on.plan(*_query(env, pair)), off.plan(*_query(env, pair))
        assert a.info["stage"] == b.info["stage"] == "repair" and a.info["stalled"] == 0
        assert runs[-1][1] is True and runs[-1][0] > REPAIR_STALL       # freed after the window
        np.testing.assert_array_equal(a.path, b.path)


def test_chomp_without_a_stall_runs_every_iterate_as_before():
    """stall_iters 0 and a window longer than the run give the same iterates bit for bit, on a
    repair that fails (the case the stop exists for); the stalling run's last iterate is the
    unstalled run's iterate at the same count."""
    env, pair = FIXTURES["stalls"][0]
    scene, s, g, rng = _query(env, pair)
    from lit_symplan import Planner
    h = Hybrid(Planner.from_checkpoint(shipped_checkpoint("fast_cpu")), repair_stall=0)
    q = h.query(scene, s, g)
    x = h.learned(q, rng)[0]
    off, never = CHOMP().optimize(x, q.arrays), CHOMP(stall_iters=1000).optimize(x, q.arrays)
    assert off.iters == never.iters == 300 and not off.free
    np.testing.assert_array_equal(off.path, never.path)
    stalled = CHOMP(stall_iters=REPAIR_STALL, stall_tol=1e-4).optimize(x, q.arrays)
    assert stalled.iters < 300 and not stalled.free
    np.testing.assert_array_equal(stalled.path, CHOMP(iters=stalled.iters, stop_when_free=False)
                                  .optimize(x, q.arrays).path)


def test_repair_stall_settings():
    from lit_symplan import Planner
    from lit_symplan.geometry import SE3Poses
    from lit_symplan.planners.chomp_space import chomp_for
    planner = Planner.from_checkpoint(shipped_checkpoint("fast_cpu"))
    assert Hybrid(planner).describe()["repair_stall"] == REPAIR_STALL
    assert Hybrid(planner, repair_stall=20).repair_stall == 20
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match="repair_stall must be an integer >= 0"):
            Hybrid(planner, repair_stall=bad)
    with pytest.raises(ValueError, match="stall_tol must be >= 0"):
        CHOMP(stall_tol=-1.0)
    with pytest.raises(ValueError, match="stall_iters must be a non-negative integer"):
        CHOMP(stall_iters=-3)

    class PoseSampler:                                         # another space: its repair has no stop
        space = SE3Poses()

        def sample(self, *a, **k):
            raise AssertionError("not sampled here")

    assert Hybrid(PoseSampler()).repair_stall == 0
    with pytest.raises(ValueError, match="only the point mass's CHOMP repair stops early"):
        Hybrid(PoseSampler(), repair=chomp_for(SE3Poses()), repair_stall=10)
