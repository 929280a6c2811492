"""benchmarks/collision_profile.py on a planted file: its counts equal ones derived here waypoint by
waypoint from the scene's own spheres, and a file of free paths profiles as free."""
import runpy
from pathlib import Path

import numpy as np

from lit_symplan.constants import ROBOT_RADIUS
from lit_symplan.eval.results import build_results, save_results
from lit_symplan.geometry import Scene, path_clearance

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "collision_profile.py"


def _scene(centre) -> Scene:
    """One sphere of radius 0.1 in an otherwise empty unit cube."""
    return Scene(sphere_centers=np.array([centre], float), sphere_radii=np.array([0.1]),
                 box_centers=np.zeros((0, 3)), box_half_extents=np.zeros((0, 3)),
                 box_rotations=np.zeros((0, 3, 3)))


def _file(tmp_path, centres, name) -> Path:
    """Two queries in two scenes; sample 0 of each the straight line x: 0.1 -> 0.9 at y = z = 0.5,
    sample 1 the same line lifted to z = 0.9 (far from the sphere)."""
    scenes = [_scene(c) for c in centres]
    start, goal = np.array([[0.1, 0.5, 0.5]] * 2), np.array([[0.9, 0.5, 0.5]] * 2)
    tau = np.linspace(0, 1, 64)[:, None]
    line = start[0] + tau * (goal[0] - start[0])
    lifted = line + np.sin(np.pi * tau) * np.array([0, 0, 0.4])
    samples = np.stack([np.stack([line, lifted])] * 2)
    clr = np.array([[float(path_clearance(samples[q, k][None], scenes[q])[0]) for k in range(2)]
                    for q in range(2)])
    d = build_results(scenes, [250, 251], np.array([0, 1]), start, goal, samples, clr, np.zeros(2),
                      pair_index=[0, 0], planner_name="planted")
    return save_results(tmp_path / f"{name}.npz", d)


def test_profile_counts_what_a_waypoint_check_counts(tmp_path):
    mod = runpy.run_path(str(SCRIPT))
    # scene 0 blocks the line at x = 0.3, scene 1 at x = 0.7: only the straight samples collide
    path = _file(tmp_path, [[0.3, 0.5, 0.5], [0.7, 0.5, 0.5]], "blocked")
    r = mod["profile"](str(path))
    assert r["free"] == 50.0 and r["not_free"] == 2
    tau = np.linspace(0, 1, 64)
    x = 0.1 + 0.8 * tau
    hit0 = np.abs(x - 0.3) < 0.1 + ROBOT_RADIUS                  # the waypoints inside the inflated sphere
    hit1 = np.abs(x - 0.7) < 0.1 + ROBOT_RADIUS
    assert r["waypoints_in_collision"] == np.concatenate([hit0, hit1]).mean()
    firsts = [np.argmax(hit0), np.argmax(hit1)]
    assert 0 < firsts[0] < 32 < firsts[1]
    assert np.allclose(r["first_hit_quartiles"], np.quantile(firsts, [0.25, 0.5, 0.75]))
    by_eighth = (hit0.reshape(8, 8).mean(1) + hit1.reshape(8, 8).mean(1)) / 2
    assert np.allclose(r["by_eighth"], by_eighth)
    assert r["between_waypoints_only"] == 0.0
    assert r["median_dense_clearance"] < -0.05


def test_profile_of_free_paths_reports_no_collision(tmp_path, capsys):
    mod = runpy.run_path(str(SCRIPT))
    path = _file(tmp_path, [[0.5, 0.1, 0.1], [0.5, 0.9, 0.1]], "free")   # spheres away from both samples
    assert mod["profile"](str(path)) == {"file": str(path), "free": 100.0, "not_free": 0}
    assert mod["main"]([str(path)]) == 0
    assert "100.00% free, 0 samples not free" in capsys.readouterr().out
