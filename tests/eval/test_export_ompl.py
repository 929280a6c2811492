"""export-ompl: the benchmark log read by OMPL's own reader (ompl.tools.readBenchmarkLog) into the
SQLite database Planner Arena opens, and every run's numbers checked against the results files."""
import json
import math
import sqlite3

import numpy as np
import pytest
from eval_helpers import StraightPlanner

import lit_symplan.planners as planners_pkg
from lit_symplan.benchmark import problems_hash
from lit_symplan.cli.evaluate import write_run
from lit_symplan.cli.main import main as cli
from lit_symplan.eval.compute_matched import compute_matched_metrics
from lit_symplan.eval.floors import PriorSampler
from lit_symplan.eval.metrics import summarize
from lit_symplan.eval.protocol import evaluate_sampler, problem_set
from lit_symplan.eval.results import load_results
from lit_symplan.report.ompl_log import smoothness

ENVS, PAIRS = "250-252", 4


def ompl_smoothness(path):
    """OMPL's smoothness written out as its scalar loop over consecutive waypoint triples."""
    s = 0.0
    for i in range(2, len(path)):
        a = float(np.linalg.norm(path[i - 1] - path[i - 2]))
        b = float(np.linalg.norm(path[i] - path[i - 1]))
        c = float(np.linalg.norm(path[i] - path[i - 2]))
        cos = (a * a + b * b - c * c) / (2 * a * b) if a > 0 and b > 0 else 1.0
        if -1.0 < cos < 1.0:
            s += (2 * (math.pi - math.acos(cos)) / (a + b)) ** 2
    return s


@pytest.fixture
def two_planners(tmp_path, monkeypatch):
    monkeypatch.setattr(planners_pkg, "PLANNERS", {"straight": StraightPlanner}, raising=False)
    assert cli(["evaluate", "--planner", "straight", "--envs", ENVS, "--pairs", str(PAIRS), "--no-progress",
                "--no-floors", "--out", str(tmp_path / "straight")]) == 0
    problems, scenes = problem_set(range(250, 253), PAIRS)
    d = evaluate_sampler(PriorSampler(std=0.08), problems, scenes, samples=6, steps=0, seed=1, progress=False,
                         name="prior")
    m = {**summarize(d), **compute_matched_metrics(d, 0, 1), "cell": "prior_sampler",
         "config": {"seed": 1, "steps": 0, "envs": ENVS}, "problems_hash": problems_hash(problems)}
    write_run(tmp_path / "learned", d, m)
    return tmp_path


def read_with_ompl(log, db):
    from ompl.tools import computeViews, readBenchmarkLog
    readBenchmarkLog(str(db), [str(log)], False)
    computeViews(str(db), False)
    con = sqlite3.connect(db)
    con.row_factory = sqlite3.Row
    return con


def test_ompl_reader_builds_the_database_with_every_run(two_planners, tmp_path):
    log = tmp_path / "bench.log"
    assert cli(["export-ompl", str(two_planners / "learned"), str(two_planners / "straight"),
                "--out", str(log)]) == 0
    con = read_with_ompl(log, tmp_path / "ompl_read.db")
    (exp,) = con.execute("SELECT * FROM experiments").fetchall()
    Q = 3 * PAIRS
    assert exp["name"] == "pointmass3d_heldout" and exp["runcount"] == Q
    assert exp["version"] == "lit_symplan 0.1.0"
    names = {r["id"]: r["name"] for r in con.execute("SELECT * FROM plannerConfigs")}
    assert sorted(names.values()) == ["prior_sampler", "straight"]
    assert {r[0] for r in con.execute("SELECT plannerid FROM bestPlannerConfigs")} == set(names)

    learned = load_results(two_planners / "learned")
    m = json.loads((two_planners / "learned" / "metrics.json").read_text())
    pid = next(i for i, n in names.items() if n == "prior_sampler")
    rows = con.execute("SELECT * FROM runs WHERE plannerid = ? ORDER BY id", (pid,)).fetchall()
    assert len(rows) == Q
    free = learned["free"]
    assert 0 < free.any(1).sum() < Q, "the fixture should hold solved and unsolved queries"
    lengths = np.linalg.norm(np.diff(learned["samples"].astype(np.float64), axis=2), axis=-1).sum(-1)
    for q, r in enumerate(rows):
        assert r["samples"] == 6 and r["free_samples"] == int(free[q].sum())
        assert r["environment"] == 250 + q // PAIRS and r["pair"] == q % PAIRS
        assert r["sampling_time"] == pytest.approx(learned["seconds"][q])
        assert r["time"] == pytest.approx(learned["seconds"][q] + m["check_seconds_per_query"])
        assert r["solved"] == int(free[q].any())
        if not free[q].any():
            assert r["solution_length"] is None and r["solution_clearance"] is None
            continue
        k = int(np.argmin(np.where(free[q], lengths[q], np.inf)))           # the shortest free sample
        assert r["solution_length"] == pytest.approx(lengths[q, k])
        assert r["solution_clearance"] == pytest.approx(learned["clearance"][q, k])
        assert r["solution_clearance"] >= 0
        smooth = ompl_smoothness(learned["samples"][q, k].astype(np.float64))
        assert r["solution_smoothness"] == pytest.approx(smooth, rel=1e-9, abs=1e-12)
    straight = load_results(two_planners / "straight")
    sid = next(i for i, n in names.items() if n == "straight")
    solved = [r[0] for r in con.execute("SELECT solved FROM runs WHERE plannerid = ? ORDER BY id", (sid,))]
    assert solved == straight["free"][:, 0].astype(int).tolist()


def test_db_flag_and_pick_clearance(two_planners, tmp_path):
    log, db = tmp_path / "b.log", tmp_path / "b.db"
    assert cli(["export-ompl", str(two_planners / "learned"), "--out", str(log), "--db", str(db),
                "--pick", "clearance"]) == 0
    learned = load_results(two_planners / "learned")
    got = [r[0] for r in sqlite3.connect(db).execute("SELECT solution_clearance FROM runs ORDER BY id")]
    best = np.where(learned["free"], learned["clearance"], -np.inf).max(1)
    assert [g for g in got if g is not None] == pytest.approx(best[np.isfinite(best)].tolist())


def test_smoothness_definition():
    line = np.linspace([0, 0, 0], [1, 0, 0], 5)
    corner = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], float)     # a right angle between unit segments
    assert smoothness(line) == pytest.approx(0, abs=1e-12)
    assert smoothness(corner) == pytest.approx((math.pi / 2) ** 2)
    rng = np.random.default_rng(0)
    for p in rng.normal(size=(5, 12, 3)):
        assert smoothness(p) == pytest.approx(ompl_smoothness(p))


def test_refusals_are_one_line(two_planners, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(planners_pkg, "PLANNERS", {"straight": StraightPlanner}, raising=False)
    assert cli(["evaluate", "--planner", "straight", "--envs", "253", "--pairs", "2", "--no-progress",
                "--no-floors", "--out", str(tmp_path / "elsewhere")]) == 0
    assert cli(["export-ompl", str(two_planners / "straight"), str(tmp_path / "elsewhere"),
                "--out", str(tmp_path / "x.log")]) == 2
    assert "not one experiment" in capsys.readouterr().err
    assert cli(["export-ompl", str(two_planners / "straight"), "--experiment", "two words",
                "--out", str(tmp_path / "x.log")]) == 2
    assert "one word" in capsys.readouterr().err
    assert cli(["export-ompl", str(tmp_path / "missing"), "--out", str(tmp_path / "x.log")]) == 2
    assert "no metrics.json" in capsys.readouterr().err
    assert not (tmp_path / "x.log").exists()
