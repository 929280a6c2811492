"""evaluate --steps 1,2,...: one results file per step count, nfe_curve, exact best-of-N in
metrics.json; the report's compute-matched curves and their shared (paired) bootstrap bands."""
import json
from types import SimpleNamespace

import numpy as np
import pytest
from eval_helpers import StraightPlanner

import lit_symplan.planners as planners_pkg
from lit_symplan.cli.main import main as cli
from lit_symplan.eval.best_of_n import best_of_n
from lit_symplan.eval.compute_matched import main_steps, network_evals_per_step, parse_steps
from lit_symplan.eval.curves import collect_curves
from lit_symplan.eval.runs import load_run

COMMON = ["--envs", "250-252", "--pairs", "2", "--no-progress", "--no-floors"]


@pytest.fixture(scope="module")
def steps_run(tiny_ckpt, tmp_path_factory):
    out = tmp_path_factory.mktemp("steps_run") / "learned"
    assert cli(["evaluate", "--ckpt", str(tiny_ckpt), "--samples", "4", "--steps", "2,1", "--out", str(out),
                "--no-residual", "--cell", "tiny", *COMMON]) == 0
    return out


@pytest.fixture
def straight_run(tmp_path, monkeypatch):
    monkeypatch.setattr(planners_pkg, "PLANNERS", {"straight": StraightPlanner}, raising=False)
    out = tmp_path / "straight"
    assert cli(["evaluate", "--planner", "straight", "--out", str(out), *COMMON]) == 0
    return out


def test_steps_list_writes_one_results_file_per_step_count(steps_run):
    m = json.loads((steps_run / "metrics.json").read_text())
    assert m["config"]["steps"] == 2                        # 8 not listed: the first value is the main file
    assert [p["steps"] for p in m["nfe_curve"]] == [1, 2]
    assert [p["dir"] for p in m["nfe_curve"]] == ["steps/1", "."]
    sub = json.loads((steps_run / "steps" / "1" / "metrics.json").read_text())
    assert sub["config"]["steps"] == 1 and sub["nfe_per_sample"] == 1 and m["nfe_per_sample"] == 2
    assert m["nfe_curve"][0]["free"] == sub["free"] and m["nfe_curve"][1]["free"] == m["free"]
    for folder, metrics in ((steps_run, m), (steps_run / "steps" / "1", sub)):
        free = np.load(folder / "results.npz")["free"]
        assert metrics["best_of_n"]["n"] == [1, 2, 3, 4]
        assert metrics["best_of_n"]["percent"] == pytest.approx(best_of_n(free).tolist())
        assert metrics["best_of_n"]["percent"][0] == pytest.approx(metrics["free"])
        assert metrics["best_of_n"]["percent"][-1] == pytest.approx(metrics["best_of_k"])
        assert metrics["check_seconds_per_query"] > 0
        assert cli(["evaluate", "--recheck", str(folder)]) == 0


def test_report_draws_the_curves_with_shared_bands(steps_run, straight_run, tmp_path):
    runs = [load_run(steps_run), load_run(straight_run)]
    c = collect_curves(runs, n_boot=200)
    learned, classical = c.best_of_n
    m = runs[0]
    assert learned.kind == "learned" and classical.kind == "classical" and len(classical.x) == 1
    assert learned.y == pytest.approx(m["best_of_n"]["percent"])
    assert [p["free"] for p in m["nfe_curve"]] == pytest.approx(c.nfe[0].y.tolist())
    assert c.nfe[0].x.tolist() == [1, 2] and c.seconds[0].notes["steps"] == [1, 2]
    for curve in c.best_of_n + c.nfe + c.seconds:
        assert np.all(curve.lo <= curve.y + 1e-9) and np.all(curve.y <= curve.hi + 1e-9)
    # paired: the same resamples for every run, so the same run twice has the very same band,
    # and another bootstrap seed moves it
    twice = collect_curves([runs[1], runs[1]], n_boot=200)
    assert np.array_equal(twice.best_of_n[0].lo, twice.best_of_n[1].lo)
    assert twice.best_of_n[0].lo[0] < twice.best_of_n[0].y[0] < twice.best_of_n[0].hi[0]   # 33%: a real band
    others = [collect_curves([runs[1]], n_boot=200, seed=s).best_of_n[0] for s in range(1, 6)]
    assert any((o.lo[0], o.hi[0]) != (twice.best_of_n[0].lo[0], twice.best_of_n[0].hi[0]) for o in others)
    assert cli(["report", str(steps_run), str(straight_run), "--out", str(tmp_path / "rep")]) == 0
    text = (tmp_path / "rep" / "report.md").read_text()
    assert "Compute-matched curves" in text and "tiny [learned]" in text
    for name in ("fig3a_success_vs_samples.png", "fig3b_free_vs_nfe.png", "fig3c_success_vs_seconds.png"):
        assert (tmp_path / "rep" / name).stat().st_size > 5000


def test_a_run_on_other_problems_is_left_out(steps_run, tmp_path, monkeypatch):
    monkeypatch.setattr(planners_pkg, "PLANNERS", {"straight": StraightPlanner}, raising=False)
    out = tmp_path / "other"
    assert cli(["evaluate", "--planner", "straight", "--out", str(out), "--envs", "253-255", "--pairs", "2",
                "--no-progress", "--no-floors"]) == 0
    c = collect_curves([load_run(steps_run), load_run(out)], n_boot=50)
    assert len(c.best_of_n) == 1 and c.skipped and "other problems" in c.skipped[0][1]


def test_a_tampered_step_file_is_refused(steps_run, tmp_path):
    import shutil
    copy = tmp_path / "copy"
    shutil.copytree(steps_run, copy)
    (copy / "steps" / "1" / "results.npz").write_bytes((copy / "results.npz").read_bytes())
    with pytest.raises(ValueError, match="sha256"):
        collect_curves([load_run(copy)], n_boot=50)


@pytest.mark.parametrize("text,match", [("2,2", "twice"), ("a", "integers"), ("4,", "comma"), ("-1", ">= 0")])
def test_bad_steps_are_one_clear_error(text, match):
    with pytest.raises(ValueError, match=match):
        parse_steps(text)


def test_steps_helpers_and_the_cli_refusals(capsys, monkeypatch):
    assert parse_steps("1,2,4,8,16,32") == [1, 2, 4, 8, 16, 32] and parse_steps(" 8 ") == [8]
    assert main_steps([1, 2, 4, 8, 16]) == 8 and main_steps([16, 4]) == 16
    monkeypatch.setattr(planners_pkg, "PLANNERS", {"straight": StraightPlanner}, raising=False)
    assert cli(["evaluate", "--planner", "straight", "--steps", "1,2", "--envs", "250"]) == 2
    assert "for a learned planner" in capsys.readouterr().err
    assert cli(["evaluate", "--planner", "straight", "--steps", "x", "--envs", "250"]) == 2
    assert "--steps takes integers" in capsys.readouterr().err


def test_frame_averaging_counts_k_network_calls_per_step():
    from lit_symplan.frames import FrameAveraging, Reduced
    fa = SimpleNamespace(field=SimpleNamespace(frame=FrameAveraging(Reduced(), k=4)))
    assert network_evals_per_step(fa) == 4
    assert network_evals_per_step(SimpleNamespace(field=SimpleNamespace(frame=Reduced()))) == 1
