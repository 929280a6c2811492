"""results.npz: round trip, validation messages naming the bad key, recheck from the file alone."""
import numpy as np
import pytest
from eval_helpers import FailingPlanner, StraightPlanner

from lit_symplan.eval.floors import GeodesicSampler, PriorSampler
from lit_symplan.eval.protocol import evaluate_classical, evaluate_sampler, problem_set
from lit_symplan.eval.results import load_results, recheck, save_results, validate_results


@pytest.fixture(scope="module")
def tiny():
    return problem_set(envs=[250, 251, 252], pairs=3)


@pytest.fixture(scope="module")
def prior_results(tiny):
    P, S = tiny
    return evaluate_sampler(PriorSampler(0.02), P, S, samples=4, steps=0, seed=1, progress=False)


def test_round_trip_and_recheck(tmp_path, prior_results):
    save_results(tmp_path / "results.npz", prior_results)
    d = load_results(tmp_path)                          # a directory means DIR/results.npz
    assert d["samples"].shape == (9, 4, 64, 3) and d["free"].dtype == bool
    assert d["planner_name"] == "prior(std=0.02)"
    rep = recheck(d)
    assert rep["ok"] and rep["free_mismatch"] == 0


def test_recheck_catches_a_tampered_flag(prior_results):
    d = dict(prior_results)
    d["clearance"] = d["clearance"].copy()
    d["clearance"][0, 0] += 0.3
    assert not recheck(d)["ok"]


@pytest.mark.parametrize("key", ["samples", "free", "sphere_radii", "query_env"])
def test_missing_key_is_named(tmp_path, prior_results, key):
    d = {k: v for k, v in prior_results.items() if k != key}
    np.savez(tmp_path / "bad.npz", **d)
    with pytest.raises(ValueError, match=f"missing keys.*{key}"):
        load_results(tmp_path / "bad.npz")


@pytest.mark.parametrize("key,value", [
    ("free", lambda d: d["free"][:, :2]),
    ("start", lambda d: d["start"][:-1]),
    ("samples", lambda d: d["samples"][:, :, :10]),
    ("box_rotations", lambda d: d["box_rotations"][:1]),
    ("query_env", lambda d: d["query_env"] + 5),
])
def test_mismatched_shapes_are_named(prior_results, key, value):
    d = dict(prior_results)
    d[key] = value(d)
    with pytest.raises(ValueError, match=key):
        validate_results(d)


def test_inconsistent_free_flag_is_refused(prior_results):
    d = dict(prior_results)
    d["free"] = ~d["free"]
    with pytest.raises(ValueError, match="disagrees"):
        validate_results(d)


def test_corrupt_file(tmp_path):
    (tmp_path / "results.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="corrupt"):
        load_results(tmp_path)
    with pytest.raises(FileNotFoundError):
        load_results(tmp_path / "nope.npz")


def test_classical_protocol_and_failure_without_path(tiny):
    P, S = tiny
    ok = evaluate_classical(StraightPlanner(), P, S, progress=False)
    line = evaluate_sampler(GeodesicSampler(), P, S, samples=1, progress=False)
    np.testing.assert_array_equal(ok["free"], line["free"])
    bad = evaluate_classical(FailingPlanner(), P, S, progress=False)
    assert not bad["free"].any() and not bad["solved"].any()
    np.testing.assert_allclose(bad["samples"], ok["samples"])    # the straight line is stored


def test_unpinned_sampler_is_refused(tiny):
    P, S = tiny

    class Drifting(GeodesicSampler):
        def sample_batch(self, *a, **k):
            return super().sample_batch(*a, **k) + 0.01

    with pytest.raises(ValueError, match="endpoints"):
        evaluate_sampler(Drifting(), P, S, samples=1, progress=False)


def test_clutter_layouts_change_obstacle_count():
    P, S = problem_set(envs=[250], pairs=2, clutter=8)
    assert S[250].n_obstacles == 8 and len(P) == 2
