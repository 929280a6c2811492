"""Metrics on hand-built results with known answers; the dense check catches a crossing segment."""
import numpy as np
import pytest
import torch
from eval_helpers import around_path, jump_path, wall_scene

from lit_symplan.constants import ROBOT_RADIUS
from lit_symplan.eval.metrics import best_of_k, free_rate, mean_clearance, score_paths, summarize
from lit_symplan.eval.results import build_results
from lit_symplan.geometry import path_clearance, sdf
from lit_symplan.geometry.scene import Scene


def _results(samples, kind="learned", solved=None):
    scene = wall_scene()
    Q = samples.shape[0]
    stacked = Scene.stack([scene])
    clr = score_paths(samples, np.zeros(Q, int), stacked)
    return build_results([scene], [7], np.zeros(Q, int), samples[:, 0, 0], samples[:, 0, -1], samples,
                         clr, np.full(Q, 0.5), solved=solved, kind=kind, planner_name="hand")


def test_planted_segment_collision_is_caught():
    path = jump_path()
    scene = wall_scene()
    # every waypoint is free for the robot sphere...
    assert sdf(torch.as_tensor(path), scene.to_torch()).min().item() > ROBOT_RADIUS
    # ...but the dense check of the polyline sees the wall between waypoints 31 and 32
    d = _results(path[None, None])
    assert not d["free"][0, 0]
    assert d["clearance"][0, 0] == pytest.approx(-0.05 - ROBOT_RADIUS, abs=1e-9)


def test_negative_control_free_path_is_free():
    d = _results(around_path()[None, None])
    assert d["free"][0, 0] and d["clearance"][0, 0] > 0


def test_known_rates_and_clearance():
    bad, good = jump_path(), around_path()
    # query 0: [good, bad, bad, bad]; query 1: [bad]*4; query 2: [good, good, bad, bad]
    S = np.stack([np.stack([good, bad, bad, bad]), np.stack([bad] * 4), np.stack([good, good, bad, bad])])
    d = _results(S)
    assert free_rate(d["free"]) == pytest.approx(100 * 3 / 12)
    assert best_of_k(d["free"]) == pytest.approx(100 * 2 / 3)
    c_good, c_bad = d["clearance"][0, 0], d["clearance"][0, 1]
    assert mean_clearance(d["clearance"], d["free"], "all") == pytest.approx((3 * c_good + 9 * c_bad) / 12)
    assert mean_clearance(d["clearance"], d["free"], "solved") == pytest.approx(c_good)
    m = summarize(d)
    assert m["clearance_over"] == "all" and m["free"] == pytest.approx(25.0)
    assert summarize(_results(S, kind="classical"))["clearance"] == pytest.approx(c_good)


def test_unsolved_is_never_free():
    good = around_path()
    d = _results(good[None, None], kind="classical", solved=np.array([[False]]))
    assert d["clearance"][0, 0] > 0 and not d["free"][0, 0]


def test_compiled_clearance_matches_torch_reference():
    from lit_symplan.benchmark import make_scene
    scene = make_scene(251)
    g = torch.Generator().manual_seed(3)
    s, e = torch.tensor([-0.8, -0.7, 0.1]), torch.tensor([0.7, 0.8, -0.2])
    line = s + torch.linspace(0, 1, 64)[:, None] * (e - s)
    paths = line + 0.05 * torch.randn(6, 64, 3, generator=g, dtype=torch.float64)
    ours = score_paths(paths.numpy()[None], np.zeros(1, int), Scene.stack([scene]))[0]
    ref = path_clearance(paths, scene.to_torch()).numpy()
    np.testing.assert_allclose(ours, ref, atol=1e-9)


def test_metric_inputs_are_checked():
    with pytest.raises(ValueError, match="empty"):
        free_rate(np.zeros((0, 3), bool))
    with pytest.raises(ValueError, match="shape"):
        best_of_k(np.zeros(4, bool))
    with pytest.raises(ValueError, match="over"):
        mean_clearance(np.zeros(3), np.ones(3, bool), "some")


# The control with an explicit pool of 2 no longer starts numba's pool here: one query's kernels run
# serially (geometry/compiled.py), so only the plain case is asserted.
@pytest.mark.parametrize("numba_threads", [None])
def test_omp_num_threads_holds_after_numba_starts_its_pool(numba_threads, tmp_path):
    """`evaluate` under OMP_NUM_THREADS=1 runs torch on, and labels its device with, 1 thread; the
    control, a numba pool of 2 given explicitly, shows why it would not: numba's pool resets the
    OpenMP thread count torch shares."""
    import json
    import os
    import subprocess
    import sys
    if (os.cpu_count() or 1) < 2:
        pytest.skip("needs two cores to tell 1 thread from the pool's")
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_NUM_THREADS", "NUMBA_NUM_THREADS")}
    env["OMP_NUM_THREADS"] = "1"
    if numba_threads:
        env["NUMBA_NUM_THREADS"] = numba_threads
    cmd = [sys.executable, "-m", "lit_symplan", "evaluate", "--planner", "straight", "--envs", "250",
           "--pairs", "1", "--no-floors", "--no-progress", "--out", str(tmp_path / "ev")]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    device = json.loads((tmp_path / "ev" / "metrics.json").read_text())["device"]
    assert f"({numba_threads or 1} torch threads)" in device
