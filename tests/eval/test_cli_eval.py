"""evaluate / compare end to end on a tiny problem set, with stand-in classical planners."""
import json

import numpy as np
import pytest
from eval_helpers import FailingPlanner, StraightPlanner
from run_fakes import fake_run

import lit_symplan.planners as planners_pkg
from lit_symplan.cli.main import main as cli


@pytest.fixture
def fake_planners(monkeypatch):
    monkeypatch.setattr(planners_pkg, "PLANNERS", {"straight": StraightPlanner, "failing": FailingPlanner},
                        raising=False)


@pytest.fixture
def two_runs(tmp_path, fake_planners):
    common = ["--envs", "250-253", "--pairs", "3", "--no-progress"]
    assert cli(["evaluate", "--planner", "straight", "--out", str(tmp_path / "a"), *common]) == 0
    assert cli(["evaluate", "--planner", "failing", "--out", str(tmp_path / "b"), "--no-floors",
                *common]) == 0
    return tmp_path


def test_evaluate_writes_results_and_metrics(two_runs, capsys):
    m = json.loads((two_runs / "a" / "metrics.json").read_text())
    assert m["queries"] == 12 and m["samples_per_query"] == 1 and m["kind"] == "classical"
    assert m["floors"]["straight"]["free"] == pytest.approx(m["free"])   # the same straight line
    assert "problems_hash" in m and m["cell"] == "straight"
    assert cli(["evaluate", "--recheck", str(two_runs / "a" / "results.npz")]) == 0
    assert "OK" in capsys.readouterr().out


def test_compare_paired(two_runs, capsys):
    a, b = str(two_runs / "a"), str(two_runs / "b")
    assert cli(["compare", a, b, "--boot", "300", "--json", str(two_runs / "c.json")]) == 0
    out = capsys.readouterr().out
    assert "95% CI" in out and "unpaired" in out
    r = json.loads((two_runs / "c.json").read_text())["paired"]
    free_a = np.load(two_runs / "a" / "results.npz")["free"].mean() * 100
    assert r["diff"] == pytest.approx(free_a)
    common = ["--envs", "250-253", "--pairs", "3", "--no-progress", "--no-floors"]
    for name, planner, seed in (("a1", "straight", "1"), ("a2", "straight", "2"), ("b1", "failing", "1")):
        assert cli(["evaluate", "--planner", planner, "--out", str(two_runs / name), "--seed", seed,
                    *common]) == 0
    a1, a2, b1 = (str(two_runs / n) for n in ("a1", "a2", "b1"))
    capsys.readouterr()
    assert cli(["compare", a, a1, a2, "--boot", "50"]) == 0                # one configuration: seeds
    assert "3 seeds of one configuration" in capsys.readouterr().out
    assert cli(["compare", a, a, a, "--boot", "50"]) == 2                  # one run three times: not seeds
    assert "same sampling seed" in capsys.readouterr().err
    assert cli(["compare", a, a1, b, "--boot", "50"]) == 0                 # two planners: every pair
    out = capsys.readouterr().out
    assert "3 runs of different configurations" in out and "SE across seeds" not in out
    assert out.count("95% CI") == 3
    assert cli(["compare", a, a1, "--vs", b, b1, "--boot", "50"]) == 0     # seed-matched groups
    assert "seed-matched" in capsys.readouterr().out


def test_compare_refuses_what_is_not_seeds_or_has_no_provenance(two_runs, capsys):
    a, b = str(two_runs / "a"), str(two_runs / "b")
    assert cli(["compare", a, b, "--seeds"]) == 2
    assert "--seeds: " in (err := capsys.readouterr().err) and "differ in planner.cell" in err
    assert cli(["compare", a, "--vs", a, b]) == 2
    assert "must each be seeds of one configuration" in capsys.readouterr().err
    assert cli(["compare", a]) == 2
    assert "at least two results files" in capsys.readouterr().err
    d = dict(np.load(two_runs / "a" / "results.npz"))
    d.pop("provenance")
    (two_runs / "old").mkdir()
    np.savez(two_runs / "old" / "results.npz", **d)
    assert cli(["compare", str(two_runs / "old"), b]) == 2
    assert "has no provenance" in capsys.readouterr().err


@pytest.fixture(scope="module")
def full_straight(tmp_path_factory):
    """The real straight line on the paper's 500 problems (a classical row, full protocol)."""
    out = tmp_path_factory.mktemp("full") / "straight"
    assert cli(["evaluate", "--planner", "straight", "--out", str(out), "--no-progress", "--no-floors"]) == 0
    return out


def test_compare_prints_the_papers_figure_only_for_its_comparison(full_straight, tmp_path, capsys):
    a = str(full_straight)
    world = fake_run(full_straight, tmp_path / "w", "world", 15.0)
    reduced = fake_run(full_straight, tmp_path / "r", "reduced_local", 80.0)
    assert cli(["compare", world, a, "--boot", "50"]) == 0
    out = capsys.readouterr().out
    assert "(paper, world - straight on its 500 held-out problems: -1.02 points, 95% CI [-3.06, +0.90]" in out
    assert "its world trained to convergence on 60 environments)" in out    # not this run's training
    assert cli(["compare", a, world, "--boot", "50"]) == 0               # reversed: the interval turns over
    assert "straight - world on its 500 held-out problems: +1.02 points, 95% CI [-0.90, +3.06]" \
        in capsys.readouterr().out
    assert cli(["compare", reduced, world, "--boot", "50"]) == 0       # no interval in the paper: rates only
    assert ("reduced_local - world on its 500 held-out problems: +64.77 points; free 79.37 and 14.60; "
            "its reduced_local and world trained to convergence on 60 environments)") \
        in capsys.readouterr().out
    for args in ([world, world], [world, a, "--metric", "best_of_k"]):   # one cell twice; another metric
        assert cli(["compare", *args, "--boot", "50"]) == 0
        assert "(paper" not in capsys.readouterr().out
    few = fake_run(full_straight, tmp_path / "few", "world", 15.0, samples=4)   # not 20 x 8
    assert cli(["compare", few, a, "--boot", "50"]) == 0
    assert "(paper" not in capsys.readouterr().out


@pytest.mark.parametrize("where", [["--envs", "0-1", "--seen-envs"],       # training environments
                                   ["--envs", "250-251", "--clutter", "5"],  # another clutter
                                   ["--envs", "250-252", "--pairs", "2"]])   # a subset of the protocol
def test_compare_prints_no_paper_figure_off_the_heldout_protocol(where, fake_planners, tmp_path, capsys):
    assert cli(["evaluate", "--planner", "straight", "--out", str(tmp_path / "s"), *where,
                "--pairs", "2", "--no-progress", "--no-floors"]) == 0
    world = fake_run(tmp_path / "s", tmp_path / "w", "world", 50.0)
    assert cli(["compare", world, str(tmp_path / "s"), "--boot", "50"]) == 0
    assert "(paper" not in capsys.readouterr().out


def test_evaluate_labels_a_subset_and_prints_no_paper_figure(fake_planners, tmp_path, capsys):
    assert cli(["evaluate", "--planner", "straight", "--out", str(tmp_path / "s"), "--envs", "250-252",
                "--pairs", "2", "--no-progress"]) == 0
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if line.startswith("| straight"))
    assert "subset of the held-out protocol, 6 queries" in row and "15.60" not in out


def test_bad_input_is_one_line(fake_planners, tmp_path, capsys):
    assert cli(["evaluate", "--planner", "nope", "--envs", "250", "--pairs", "1"]) == 2
    assert "unknown planner" in capsys.readouterr().err
    assert cli(["evaluate", "--ckpt", str(tmp_path / "missing.ckpt")]) == 2
    assert cli(["evaluate", "--planner", "straight", "--envs", "x-y"]) == 2
    assert cli(["compare", str(tmp_path / "no.npz"), str(tmp_path / "no2.npz")]) == 2


@pytest.mark.slow
def test_evaluate_checkpoint_end_to_end(tiny_ckpt, tmp_path, capsys):
    out = tmp_path / "learned"
    assert cli(["evaluate", "--ckpt", str(tiny_ckpt), "--envs", "250-251", "--pairs", "2", "--samples", "3",
                "--steps", "2", "--out", str(out), "--no-progress", "--tag", "train_envs=4"]) == 0
    text = capsys.readouterr().out
    assert "residual so2 K=9" in text and "scene code" in text
    m = json.loads((out / "metrics.json").read_text())
    assert m["kind"] == "learned" and m["clearance_over"] == "all" and m["samples_per_query"] == 3
    assert {(r["action"], r["K"]) for r in m["residual"]} == {("so2", 9), ("so2", 32), ("se3", 9),
                                                              ("se3", 32)}
    assert m["scene_code_std"]["mean"] > 0                     # reduced frame: the code varies with the query
    assert m["tags"] == {"train_envs": 4} and "floors" in m
    from lit_symplan import Planner
    assert m["config"]["precision"] == Planner.from_checkpoint(tiny_ckpt).sample_precision   # "auto" resolved
    assert cli(["evaluate", "--recheck", str(out)]) == 0
    assert cli(["show", "--results", str(out), "--query", "0", "--cdn"]) == 0


def test_evaluate_precision_flag_is_recorded(tiny_ckpt, tmp_path, capsys):
    runs = {}
    for p in ("32", "bf16"):
        out = tmp_path / p
        assert cli(["evaluate", "--ckpt", str(tiny_ckpt), "--envs", "250", "--pairs", "1", "--samples", "2",
                    "--steps", "2", "--out", str(out), "--no-progress", "--no-floors", "--no-residual",
                    "--precision", p]) == 0
        runs[p] = json.loads((out / "metrics.json").read_text())
        assert runs[p]["config"]["precision"] == p
    assert cli(["evaluate", "--ckpt", str(tiny_ckpt), "--precision", "fp16"]) == 2
    assert "invalid choice: 'fp16'" in capsys.readouterr().err


def test_a_second_evaluate_on_one_out_is_refused(fake_planners, tmp_path, capsys):
    """evaluate holds its --out directory's lock: another run writing there is refused in one line
    and the first run's files are untouched (control: the same call once the lock is free)."""
    from lit_symplan.data.lock import output_lock
    out = tmp_path / "run"
    with output_lock(out, "evaluate --out"):                  # stands in for a run in progress
        assert cli(["evaluate", "--planner", "straight", "--envs", "250", "--pairs", "1", "--no-progress",
                    "--no-floors", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert "is being written by `evaluate --out`" in err and len(err.strip().splitlines()) == 1
        assert not (out / "results.npz").exists()
    assert cli(["evaluate", "--planner", "straight", "--envs", "250", "--pairs", "1", "--no-progress",
                "--no-floors", "--out", str(out)]) == 0
    assert (out / "results.npz").exists()
