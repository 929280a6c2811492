"""Every command on a rigid-body (pose) results file: evaluate (learned, hybrid, classical),
recheck, compare, report, show, export-ompl and compare-planners, each with a negative control
where one makes sense. One schema: samples (Q, K, 64, 7), start/goal (Q, 7), state_space "se3"."""
import json

import numpy as np
import pytest
from rigid_helpers import RIGID_EVAL
from run_fakes import fake_run

from lit_symplan import Planner
from lit_symplan.cli.main import main as cli
from lit_symplan.eval.results import check_benchmark, load_benchmark_results, load_results, save_results


def test_evaluate_a_rigid_checkpoint_writes_the_one_schema(rigid_learned_run):
    d = load_benchmark_results(rigid_learned_run)
    assert d["state_space"] == "se3" and d["samples"].shape == (4, 3, 64, 7) and d["start"].shape == (4, 7)
    assert not {"samples_pose", "start_pose", "goal_pose"} & set(d)
    np.testing.assert_allclose(np.linalg.norm(d["samples"][..., 3:], axis=-1), 1, atol=1e-5)
    m = json.loads((rigid_learned_run / "metrics.json").read_text())
    assert m["state_space"] == "se3" and m["cell"] == "rigid_reduced" and m["kind"] == "learned"
    assert set(m["floors"]) == {"geodesic", "prior"} and "residual" not in m    # the residual: points only
    assert m["config"]["samples"] == 3 and len(m["problems_hash"]) == 64


def test_recheck_reproduces_a_rigid_file_and_catches_one_flipped_flag(rigid_learned_run, tmp_path, capsys):
    assert cli(["evaluate", "--recheck", str(rigid_learned_run / "results.npz")]) == 0
    assert "0 free flags differ" in capsys.readouterr().out
    d = load_results(rigid_learned_run)
    d["clearance"] = d["clearance"].copy()
    d["clearance"][0, 0] = 0.01 if d["clearance"][0, 0] < 0 else -0.01     # consistent with the flag
    d["free"] = d["solved"] & (d["clearance"] >= 0)
    save_results(tmp_path / "results.npz", d)
    assert cli(["evaluate", "--recheck", str(tmp_path / "results.npz")]) == 1
    assert "1 free flags differ" in capsys.readouterr().out


def test_check_benchmark_checks_the_pose_queries(rigid_learned_run):
    d = load_results(rigid_learned_run)
    check_benchmark(d)
    bad = dict(d, start=d["start"].copy())
    bad["start"][0, 3:] = [0.0, 1.0, 0.0, 0.0]                  # another orientation, same position
    with pytest.raises(ValueError, match="queries stored for environment 250 are not its benchmark"):
        check_benchmark(bad)
    with pytest.raises(ValueError, match="unknown state space 'mars'"):
        check_benchmark(dict(d, state_space=np.array("mars")))


@pytest.fixture(scope="module")
def rigid_floor_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("rigid_floor") / "geodesic"
    assert cli(["evaluate", "--domain", "rigid", "--planner", "geodesic", *RIGID_EVAL, "--no-floors",
                "--out", str(out)]) == 0
    return out


def test_compare_two_rigid_runs_and_refuse_a_point_mass_one(rigid_learned_run, rigid_floor_run, tmp_path,
                                                            capsys):
    assert cli(["compare", str(rigid_learned_run), str(rigid_floor_run), "--boot", "20"]) == 0
    out = capsys.readouterr().out
    assert "95% CI" in out and "paper" not in out
    point = tmp_path / "point"
    assert cli(["evaluate", "--planner", "straight", "--envs", "250,251", "--pairs", "2", "--no-floors",
                "--no-progress", "--out", str(point)]) == 0
    assert cli(["compare", str(rigid_floor_run), str(point), "--boot", "20"]) == 2
    assert "different state spaces" in capsys.readouterr().err


@pytest.fixture(scope="module")
def rigid_full_floor(tmp_path_factory):
    """The geodesic floor on the 500 rigid held-out problems: the problems fake cells are written on."""
    out = tmp_path_factory.mktemp("rigid_full") / "geodesic"
    assert cli(["evaluate", "--domain", "rigid", "--planner", "geodesic", "--no-floors", "--no-progress",
                "--out", str(out)]) == 0
    return out


def test_report_puts_rigid_runs_in_the_replications_table(rigid_learned_run, rigid_full_floor, tmp_path):
    base = json.loads((rigid_full_floor / "metrics.json").read_text())
    floors = {"geodesic": {"free": base["free"], "best_of_k": base["best_of_k"]},
              "prior": {"free": 0.0, "best_of_k": 0.0, "std": 0.2, "samples": 20}}
    world = fake_run(rigid_full_floor, tmp_path / "world", "rigid_world", 3.0, floors=floors)
    reduced = fake_run(rigid_full_floor, tmp_path / "reduced", "rigid_reduced", 6.0)
    # a classical pose run (its rate is not what is checked: a low one keeps fake_run's search short)
    expert_like = fake_run(rigid_full_floor, tmp_path / "expert", "expert", 9.0, kind="classical")
    assert cli(["report", world, reduced, expert_like, str(rigid_learned_run), "--out",
                str(tmp_path / "rep")]) == 0
    text = (tmp_path / "rep" / "report.md").read_text()
    rep = text.split("## Table replications")[1].split("##")[0]
    rigid = rep.split("**SE(3) rigid body")[1].split("**DDPM")[0]
    assert f"floor 4.8 (ours {base['free']:.2f})" in rigid
    row = next(r for r in rigid.splitlines() if r.startswith("| 20 ep."))
    assert row == "| 20 ep. | 3.00 | 2.80 | 6.00 | 6.20 | +3.00 | +3.40 |"
    assert "| 155/159 ep. | not run |" in rigid                      # no longer run was given
    floors_table = text.split("## Table floors")[1].split("##")[0]
    expert_row = next(r for r in floors_table.splitlines() if r.startswith("| expert"))
    assert "not run" in expert_row                    # the pose run never lands in the point mass's row
    assert "state space se3" in text.split("## Table floors")[0]
    # the 4-query run of the tiny checkpoint: a subset, listed apart, never in the replications rows
    other = text.split("## Runs on other problems")[1]
    assert "| rigid_reduced | subset of the held-out protocol, 4 queries |" in other


def test_show_draws_a_rigid_query(rigid_learned_run, tmp_path, capsys):
    out = tmp_path / "q.html"
    assert cli(["show", "--results", str(rigid_learned_run), "--query", "1", "--out", str(out)]) == 0
    assert out.stat().st_size > 1000 and "samples free" in capsys.readouterr().out
    assert cli(["show", "--results", str(rigid_learned_run), "--query", "9"]) == 2


def test_segment_clearance_is_the_pose_check(rigid_learned_run):
    from lit_symplan.eval.results import results_scene
    from lit_symplan.eval.show import segment_clearance
    from lit_symplan.geometry import SE3Poses
    d = load_results(rigid_learned_run)
    e = int(d["query_env"][0])
    for k in range(d["samples"].shape[1]):
        seg = segment_clearance(d["samples"][0, k], results_scene(d)[e], space=SE3Poses())
        assert seg.shape == (63,) and seg.min() == pytest.approx(d["clearance"][0, k], abs=1e-6)


def test_export_ompl_writes_rigid_runs_and_refuses_mixed_spaces(rigid_learned_run, rigid_floor_run,
                                                                tmp_path, capsys):
    log = tmp_path / "bench.log"
    assert cli(["export-ompl", str(rigid_learned_run), str(rigid_floor_run), "--out", str(log)]) == 0
    text = log.read_text()
    assert "state space = se3" in text and "4 runs per planner" in text
    point = tmp_path / "point"
    assert cli(["evaluate", "--planner", "straight", "--envs", "250,251", "--pairs", "2", "--no-floors",
                "--no-progress", "--out", str(point)]) == 0
    assert cli(["export-ompl", str(rigid_floor_run), str(point), "--out", str(tmp_path / "x.log")]) == 2
    assert "different state spaces" in capsys.readouterr().err


def test_hybrid_on_poses_solves_every_query_with_the_se3_expert(tiny_rigid_ckpt, tmp_path):
    out = tmp_path / "hybrid"
    assert cli(["evaluate", "--planner", "hybrid", "--ckpt", str(tiny_rigid_ckpt), *RIGID_EVAL,
                "--steps", "2", "--hybrid-samples", "4", "--no-floors", "--out", str(out)]) == 0
    d = load_benchmark_results(out)
    assert d["samples"].shape == (4, 1, 64, 7) and d["free"].all()
    m = json.loads((out / "metrics.json").read_text())
    h = m["config"]["hybrid"]
    assert h["repair_from"] == 3 and h["repair_iters"] == 300 and "repair" not in h
    assert h["fallback"] == "rigid_expert" and h["state_space"] == "se3" and m["free"] == 100.0
    stages = {q["stage"] for q in json.loads((out / "queries.json").read_text())}
    assert stages <= {"learned", "repair", "fallback"}


def test_hybrid_refuses_the_point_chomp_as_a_pose_repair(tiny_rigid_ckpt):
    from lit_symplan.planners import CHOMP, Hybrid
    with pytest.raises(ValueError, match="a CHOMP in Euclidean3"):
        Hybrid(Planner.from_checkpoint(tiny_rigid_ckpt), repair=CHOMP())


def test_compare_planners_on_poses(tiny_rigid_ckpt, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert cli(["compare-planners", "--ckpt", str(tiny_rigid_ckpt), "--planners", "hybrid", "geodesic",
                *RIGID_EVAL, "--steps", "2", "--hybrid-samples", "2", "--out", str(out)]) == 0
    assert "| hybrid | 100.0 |" in capsys.readouterr().out
    for n in ("hybrid", "geodesic"):
        d = load_benchmark_results(out / n)
        assert d["state_space"] == "se3" and d["samples"].shape == (4, 1, 64, 7)
    assert cli(["compare-planners", "--domain", "rigid", "--planners", "rrt_connect", *RIGID_EVAL,
                "--out", str(tmp_path / "bad")]) == 2
    assert "unknown planner 'rrt_connect'" in capsys.readouterr().err


def test_the_heldout_callback_measures_a_pose_model_on_pose_problems(tiny_rigid_ckpt):
    from lit_symplan.eval.callbacks import HeldoutFreeRate
    planner = Planner.from_checkpoint(tiny_rigid_ckpt)
    d = HeldoutFreeRate(envs="250", pairs=2, samples=2, steps=2, log_plots=False).measure(planner)
    assert d["state_space"] == "se3" and d["samples"].shape == (2, 2, 64, 7)


def test_evaluate_the_se3_expert_and_refuse_a_foreign_domain(tiny_rigid_ckpt, tmp_path, capsys):
    out = tmp_path / "expert"
    assert cli(["evaluate", "--domain", "rigid", "--planner", "expert", "--envs", "250", "--pairs", "1",
                "--no-floors", "--no-progress", "--out", str(out)]) == 0
    d = load_benchmark_results(out)
    assert d["free"].all() and d["kind"] == "classical" and d["samples"].shape == (1, 1, 64, 7)
    assert cli(["evaluate", "--domain", "pointmass", "--ckpt", str(tiny_rigid_ckpt), *RIGID_EVAL]) == 2
    assert "plans in SE3Poses()" in capsys.readouterr().err
