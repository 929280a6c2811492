"""OMPL's harness runs the learned planner: ``ompl.tools.Benchmark`` with it beside RRTConnect,
PRM and BIT* on a held-out problem of each space, the log read by OMPL's own readBenchmarkLog
into a database that holds every run of every planner, the learned planner's settings and
per-run stage; ``ompl-benchmark`` end to end, its first runs being ``evaluate --planner hybrid``'s."""
import json
import sqlite3

import numpy as np
import pytest
from ompl_helpers import BentGeodesics, heldout, spaces

from lit_symplan.ompl.harness import STAGES, annotate_log, benchmark_problem
from lit_symplan.planners import Hybrid
from lit_symplan.report.ompl_log import write_database


def rows(db, sql):
    con = sqlite3.connect(str(db))
    try:
        return con.execute(sql).fetchall()
    finally:
        con.close()


@pytest.mark.parametrize("space", spaces())
def test_benchmark_runs_every_planner_and_ompls_reader_loads_the_log(space, tmp_path):
    problems, scenes = heldout(space, envs=(251,), pairs=1)
    p = problems[0]
    hybrid = Hybrid(BentGeodesics(space, 0.5), samples=4, steps=1)
    runs = benchmark_problem(hybrid, space, scenes[p.env_index], p, 0, runs=2, time_limit=0.3)
    assert len(runs.stages) == 2 and all(s in STAGES for s, _ in runs.stages)
    log = tmp_path / "q0.log"
    log.write_text(runs.log)
    db = write_database([log], tmp_path / "bench.db")
    got = dict(rows(db, "SELECT p.name, count(*) FROM runs r JOIN plannerConfigs p ON r.plannerid = p.id "
                        "GROUP BY p.name"))
    assert got == {"geometric_lit_symplan": 2, "geometric_RRTConnect": 2, "geometric_PRM": 2,
                   "geometric_kBITstar": 2}
    settings = rows(db, "SELECT settings FROM plannerConfigs WHERE name = 'geometric_lit_symplan'")[0][0]
    for line in ("samples = 4", "steps = 1", "fallback = RRTConnect", "temperature = 1.0"):
        assert line in settings
    stages = rows(db, "SELECT stage, checked_samples FROM runs WHERE stage IS NOT NULL")
    assert [(STAGES[s], c) for s, c in stages] == [tuple(x) for x in runs.stages]
    enum = rows(db, "SELECT description FROM enums WHERE name = 'stage' ORDER BY value")
    assert enum == [(s,) for s in STAGES]
    assert rows(db, "SELECT environment, pair, query FROM experiments") == [(p.env_index, p.pair_index, 0)]
    views = {r[0] for r in rows(db, "SELECT name FROM sqlite_master WHERE type = 'view'")}
    assert "bestPlannerConfigs" in views


def test_the_first_run_is_the_hybrids_query():
    from lit_symplan.geometry.spaces import Euclidean3
    space = Euclidean3()
    problems, scenes = heldout(space, pairs=2)
    hybrid = Hybrid(BentGeodesics(space), samples=6, steps=1)
    for q, p in enumerate(problems):
        runs = benchmark_problem(hybrid, space, scenes[p.env_index], p, q, baselines=("RRTConnect",), runs=2,
                                 time_limit=120.0, seed=3)
        res = hybrid.plan(scenes[p.env_index], p.start, p.goal, np.random.default_rng([3, q]))
        assert runs.stages[0][0] == res.info["stage"] and np.array_equal(runs.paths[0], res.path)


def test_annotate_log_refuses_a_log_it_does_not_understand():
    with pytest.raises(ValueError, match="no enum line"):
        annotate_log("OMPL version 2\n", "geometric_x", {}, [])
    text = "OMPL version 2\n1 enum type\nstatus|a|b\n1 planners\ngeometric_other\n0 common properties\n"
    with pytest.raises(ValueError, match="'geometric_x' is not in the log"):
        annotate_log(text, "geometric_x", {}, [])


@pytest.mark.slow
def test_ompl_benchmark_command_matches_evaluate_planner_hybrid(tmp_path):
    """The command on two held-out problems with the shipped fast checkpoint: OMPL's database
    holds both planners' runs, and the learned planner's first runs solve what `evaluate
    --planner hybrid` solves, with its paths."""
    from lit_symplan.cli.main import main as cli
    from lit_symplan.eval.results import load_results
    ckpt = "lit_symplan/checkpoints/fast_cpu.ckpt"
    common = ["--ckpt", ckpt, "--envs", "250", "--pairs", "2", "--steps", "1"]
    assert cli(["ompl-benchmark", *common, "--baselines", "RRTConnect", "--max-time", "120",
                "--compare-hybrid", "--out", str(tmp_path / "ob")]) == 0
    assert cli(["evaluate", "--planner", "hybrid", *common, "--no-progress",
                "--out", str(tmp_path / "ev")]) == 0
    summary = json.loads((tmp_path / "ob" / "summary.json").read_text())
    assert summary["planners"]["geometric_lit_symplan"]["runs"] == 2
    assert summary["planners"]["geometric_RRTConnect"]["runs"] == 2
    assert summary["vs_hybrid"] == {"problems": 2, "ompl_first_run_solved": 2, "hybrid_solved": 2,
                                    "same_path": 2, "same_stage": 2}
    d = load_results(tmp_path / "ev")
    assert [r["solved"][0] for r in summary["queries"]] == np.asarray(d["solved"])[:, 0].tolist()
    queries = json.loads((tmp_path / "ev" / "queries.json").read_text())
    assert [r["stages"][0] for r in summary["queries"]] == [q["stage"] for q in queries]
    first = np.load(tmp_path / "ob" / "first_runs.npz")
    for q in range(2):
        np.testing.assert_allclose(first[f"q{q}"], np.asarray(d["samples"])[q, 0], rtol=0, atol=1e-6)
