"""Rechecks trust nothing in the file: rho, spacing, scenes and queries are the benchmark's; evaluate
writes results.npz and metrics.json together, after everything that can fail."""
import json

import numpy as np
import pytest

from lit_symplan.cli.main import main as cli
from lit_symplan.constants import ROBOT_RADIUS, SPACING
from lit_symplan.eval.results import build_results, load_results, save_results
from lit_symplan.geometry.compiled import clearance_multi


@pytest.fixture(scope="module")
def straight_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("straight")
    assert cli(["evaluate", "--planner", "straight", "--envs", "250-251", "--pairs", "3", "--no-progress",
                "--no-floors", "--out", str(out)]) == 0
    return out


def _forge(d, out, rho=ROBOT_RADIUS, spacing=SPACING, **scene):
    """A self-consistent results file: free and clearance recomputed for the forged rho/spacing/scenes."""
    d = {**d, **scene}
    Q, K = d["free"].shape
    from lit_symplan.eval.results import results_scene
    clr = clearance_multi(np.asarray(d["samples"], np.float64).reshape(Q * K, 64, 3),
                          np.repeat(d["query_env"], K), results_scene(d), spacing=spacing, rho=rho).reshape(Q,
                                                                                                            K)
    clr = np.minimum(clr, 10.0)                          # no obstacle at all: inf, which the schema refuses
    n = len(d["env_index"])
    from lit_symplan.geometry.scene import Scene
    scenes = [Scene(*(np.asarray(d[k][i]) for k in ("sphere_centers", "sphere_radii", "box_centers",
                                                       "box_half_extents", "box_rotations")),
                    sphere_count=d["sphere_count"][i], box_count=d["box_count"][i]) for i in range(n)]
    scenes = [s.replace(sphere_centers=s.sphere_centers[:int(s.sphere_count)],
                        sphere_radii=s.sphere_radii[:int(s.sphere_count)],
                        box_centers=s.box_centers[:int(s.box_count)],
                        box_half_extents=s.box_half_extents[:int(s.box_count)],
                        box_rotations=s.box_rotations[:int(s.box_count)], sphere_count=None, box_count=None)
              for s in scenes]
    f = build_results(scenes, d["env_index"], d["query_env"], d["start"], d["goal"], d["samples"], clr,
                      d["seconds"], solved=d["solved"], pair_index=d["pair_index"], planner_name="straight",
                      kind="classical", robot_radius=rho, spacing=spacing)
    save_results(out, f)
    return f


def _one_line_error(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:")
    return err[0]


def test_an_honest_file_rechecks_and_a_forged_copy_of_it_too(straight_run, tmp_path, capsys):
    d = load_results(straight_run)
    _forge(d, tmp_path / "same.npz")                     # control: the forger reproduces an honest file
    assert cli(["evaluate", "--recheck", str(tmp_path / "same.npz")]) == 0
    assert "OK" in capsys.readouterr().out


@pytest.mark.parametrize("forgery,match", [
    (dict(rho=ROBOT_RADIUS / 2), "robot_radius 0.015 is not the benchmark's 0.03"),
    (dict(spacing=0.5), "spacing 0.5 is not the benchmark's 0.01"),
    ("erase", "the scene stored for environment 250 is not the benchmark's"),
    ("no_obstacles", "the queries stored for environment 250 are not its benchmark start-goal pairs"),
])
def test_recheck_and_compare_refuse_a_consistent_forgery(straight_run, tmp_path, capsys, forgery, match):
    d = load_results(straight_run)
    if forgery == "erase":                                 # radii shrunk to nothing, counts kept
        f = _forge(d, tmp_path / "f.npz", sphere_radii=np.zeros_like(d["sphere_radii"]))
    elif forgery == "no_obstacles":                        # claims the empty (clutter 0) layout
        f = _forge(d, tmp_path / "f.npz", sphere_count=np.zeros_like(d["sphere_count"]),
                   box_count=np.zeros_like(d["box_count"]))
    else:
        f = _forge(d, tmp_path / "f.npz", **forgery)
    assert f["free"].mean() >= d["free"].mean()
    assert cli(["evaluate", "--recheck", str(tmp_path / "f.npz")]) == 2
    assert match in _one_line_error(capsys)
    assert cli(["compare", str(straight_run), str(tmp_path / "f.npz"), "--boot", "20"]) == 2
    assert match in _one_line_error(capsys)


def test_report_refuses_results_that_are_not_the_metrics_ones(straight_run, tmp_path, capsys):
    import shutil
    run = tmp_path / "run"
    shutil.copytree(straight_run, run)
    assert cli(["report", str(run), "--out", str(tmp_path / "rep")]) == 0        # control
    capsys.readouterr()
    _forge(load_results(run), run / "results.npz", rho=ROBOT_RADIUS / 2)
    assert cli(["report", str(run), "--out", str(tmp_path / "rep")]) == 2
    assert "results.npz is not the file metrics.json was written with" in _one_line_error(capsys)
    m = json.loads((run / "metrics.json").read_text())
    m.pop("results_sha256")
    (run / "metrics.json").write_text(json.dumps(m))
    assert cli(["report", str(run), "--out", str(tmp_path / "rep")]) == 2
    assert "robot_radius 0.015 is not the benchmark's" in _one_line_error(capsys)


def test_a_failing_evaluate_writes_nothing(tmp_path, capsys):
    out = tmp_path / "bad"
    assert cli(["evaluate", "--planner", "straight", "--envs", "250", "--pairs", "1", "--no-progress",
                "--out", str(out), "--tag", "run_seed1"]) == 2
    assert "--tag expects KEY=VALUE" in _one_line_error(capsys)
    assert not out.exists()


def test_metrics_names_the_results_it_was_written_with(straight_run):
    from lit_symplan.data.manifest import sha256_file
    m = json.loads((straight_run / "metrics.json").read_text())
    assert m["results_sha256"] == sha256_file(straight_run / "results.npz")


class _BentPlanner:
    """A classical planner whose solutions bend off the straight line (a detour through z)."""

    name = "bent"

    def plan(self, scene, start, goal, rng):
        from lit_symplan.planners.base import PlanResult
        t = np.linspace(0, 1, 64)[:, None]
        path = start + t * (goal - start) + np.sin(np.pi * t) * np.array([0.0, 0.0, 0.05])
        return PlanResult(path, True, "", 0.0)


@pytest.mark.parametrize("kind", ["classical", "learned"])
def test_recheck_rederives_solved(kind, tmp_path, monkeypatch, capsys):
    """Unsolved must mean 'no path': every learned sample is returned, and a classical failure
    stores the straight line. Marking solutions unsolved (free 0.00 in every table) is caught."""
    import lit_symplan.planners as planners_pkg
    from lit_symplan.eval.results import recheck
    monkeypatch.setattr(planners_pkg, "PLANNERS", {"bent": _BentPlanner}, raising=False)
    assert cli(["evaluate", "--planner", "bent", "--envs", "250-251", "--pairs", "2", "--no-progress",
                "--no-floors", "--out", str(tmp_path / "run")]) == 0
    d = load_results(tmp_path / "run")
    d["kind"] = kind
    assert recheck(d)["ok"]                                             # control: as written
    n_free = int(d["free"].sum())
    assert n_free > 0
    d["solved"] = np.zeros_like(d["solved"])
    d["free"] = np.zeros_like(d["free"])
    save_results(tmp_path / "tampered.npz", d)                          # self-consistent: free = solved & ...
    rep = recheck(load_results(tmp_path / "tampered.npz"))
    # a classical failure may store its own colliding attempt; a free one marked unsolved is caught
    assert not rep["ok"] and rep["solved_mismatch"] == (n_free if kind == "classical" else d["free"].size)
    assert cli(["evaluate", "--recheck", str(tmp_path / "tampered.npz")]) == 1
    assert "MISMATCH" in capsys.readouterr().out


class _StuckPlanner:
    """A classical planner that fails and returns its attempt: a detour through the scene's first
    sphere, in collision (as CHOMP returns a path still colliding after its iterations)."""

    name = "stuck"

    def plan(self, scene, start, goal, rng):
        from lit_symplan.planners.base import PlanResult
        c = np.asarray(scene.sphere_centers, np.float64)[0]
        t = np.linspace(0, 1, 64)[:, None]
        bend = np.where(t < 0.5, 2 * t, 2 - 2 * t)                       # 0 -> 1 at the middle -> 0
        line = start + t * (goal - start)
        path = line + bend * (c - (start + goal) / 2)                   # the middle waypoint at c
        return PlanResult(path, False, "still colliding", 0.0)


def test_recheck_backs_a_classical_failure_that_stores_its_colliding_attempt(tmp_path, monkeypatch):
    import lit_symplan.planners as planners_pkg
    from lit_symplan.eval.results import recheck
    monkeypatch.setattr(planners_pkg, "PLANNERS", {"stuck": _StuckPlanner}, raising=False)
    assert cli(["evaluate", "--planner", "stuck", "--envs", "250-251", "--pairs", "2", "--no-progress",
                "--no-floors", "--out", str(tmp_path / "run")]) == 0
    d = load_results(tmp_path / "run")
    assert str(d["kind"]) == "classical" and not d["solved"].any() and (d["clearance"] < 0).all()
    assert recheck(d)["ok"]
    # control: the same failure flags on free, bent paths are what the check exists to catch
    t = np.linspace(0, 1, 64)[None, None, :, None]
    bent = d["start"][:, None, None] + t * (d["goal"] - d["start"])[:, None, None] \
        + np.sin(np.pi * t) * np.array([0.0, 0.0, 1e-4])
    from lit_symplan.eval.results import results_scene
    Q, K = d["solved"].shape
    d["samples"] = np.broadcast_to(bent, (Q, K, 64, 3)).astype(d["samples"].dtype)
    clr = clearance_multi(np.asarray(d["samples"], np.float64).reshape(Q * K, 64, 3),
                          np.repeat(d["query_env"], K), results_scene(d)).reshape(Q, K)
    d["clearance"] = clr
    rep = recheck(d)
    assert rep["solved_mismatch"] == int((clr >= 0).sum()) > 0 and not rep["ok"]
