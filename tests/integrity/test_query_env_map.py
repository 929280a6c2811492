"""Each (query, sample) row is checked against its own query's environment, on several
environments, by the scorer (``eval.metrics.score_paths``) and by ``recheck`` called as a library
function; and ``recheck`` runs the benchmark check first, as the CLI does.

The map is np.repeat(query_env, K): rows are query-major. np.tile would pair sample k of query q
with another query's scene, which only shows when queries of one file sit in different scenes.
"""
import numpy as np
import pytest

from lit_symplan.benchmark import heldout_problems, make_scene
from lit_symplan.eval import results as results_mod
from lit_symplan.eval.metrics import score_paths
from lit_symplan.eval.results import build_results, recheck
from lit_symplan.geometry import Scene, path_clearance

ENVS, PAIRS, K = (250, 251, 252), 2, 3


def _file(move_sphere: bool = False) -> dict:
    """A results mapping of jittered straight lines on 3 environments x 2 pairs x K samples,
    clearance scored query by query against its own scene (the reference, torch)."""
    rng = np.random.default_rng(0)
    problems = heldout_problems(envs=ENVS, pairs=PAIRS)
    scenes = [make_scene(e) for e in ENVS]
    if move_sphere:                          # a forged scene: its first sphere far outside the cube
        c = np.array(scenes[1].sphere_centers, np.float64)
        c[0] = [5.0, 5.0, 5.0]
        scenes[1] = scenes[1].replace(sphere_centers=c)
    query_env = np.array([ENVS.index(p.env_index) for p in problems])
    start, goal = np.stack([p.start for p in problems]), np.stack([p.goal for p in problems])
    tau = np.linspace(0, 1, 64)[None, None, :, None]
    bump = np.sin(np.pi * tau) * rng.normal(scale=0.15, size=(len(problems), K, 1, 3))
    samples = start[:, None, None] + tau * (goal - start)[:, None, None] + bump
    clr = np.stack([[float(path_clearance(samples[q, k][None], scenes[query_env[q]])[0]) for k in range(K)]
                    for q in range(len(problems))])
    return build_results(scenes, list(ENVS), query_env, start, goal, samples, clr, np.zeros(len(problems)),
                         pair_index=[p.pair_index for p in problems], planner_name="jitter")


@pytest.fixture(scope="module")
def honest():
    d = _file()
    assert len(set(d["query_env"].tolist())) == len(ENVS) and 0 < d["free"].mean() < 1
    return d


def test_score_paths_uses_each_querys_environment(honest):
    got = score_paths(honest["samples"], honest["query_env"], Scene.stack([make_scene(e) for e in ENVS]))
    assert np.allclose(got, honest["clearance"], atol=1e-9, rtol=0)


def test_negative_control_tiled_map_scores_other_scenes(honest):
    from lit_symplan.geometry.compiled import clearance_multi
    Q = honest["free"].shape[0]
    tiled = np.tile(honest["query_env"], K)
    wrong = clearance_multi(np.asarray(honest["samples"], np.float64).reshape(Q * K, 64, 3), tiled,
                            Scene.stack([make_scene(e) for e in ENVS])).reshape(Q, K)
    assert np.abs(wrong - honest["clearance"]).max() > 1e-3


def test_recheck_as_a_library_call_reproduces_an_honest_file(honest):
    rep = recheck(honest)
    assert rep["ok"] and rep["free_mismatch"] == 0 and rep["samples"] == honest["free"].size


def test_recheck_as_a_library_call_refuses_a_forged_scene():
    forged = _file(move_sphere=True)             # self-consistent: clearance scored on the forged scene
    with pytest.raises(ValueError, match="environment 251 is not the benchmark's"):
        recheck(forged)


def test_negative_control_without_the_benchmark_check_the_forgery_passes(monkeypatch):
    monkeypatch.setattr(results_mod, "check_benchmark", lambda d, name="results": None)
    assert recheck(_file(move_sphere=True))["ok"]
