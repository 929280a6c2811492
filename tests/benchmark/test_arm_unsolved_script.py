"""benchmarks/arm_unsolved.py's single-planner mode: a named problem solved by one OMPL planner on the
expert's checks, the path re-derived as free with the problem's ends, a rerun skipped, and one-line
errors for what it cannot take."""
import json
import runpy
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pytorch_kinematics")
pytest.importorskip("ompl")

from lit_symplan.benchmark.streams import heldout_problem_named  # noqa: E402
from lit_symplan.geometry.arm_collision import arm_clearance  # noqa: E402
from lit_symplan.geometry.spaces import space_named  # noqa: E402

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "arm_unsolved.py"


def test_one_planner_solves_a_named_problem_and_a_rerun_is_skipped(tmp_path, capsys):
    main = runpy.run_path(str(SCRIPT))["main"]
    args = ["--problems", "250/1", "--planner", "BKPIECE1", "--range", "0.3", "--max-iterations", "5000",
            "--seeds", "1", "--out", str(tmp_path)]
    main(args)
    out = json.loads(capsys.readouterr().out)
    assert out["solved"] == ["250/1"]
    (rec,) = [json.loads(line) for line in (tmp_path / "arm_unsolved.jsonl").read_text().splitlines()]
    assert rec["planner"] == "BKPIECE1" and rec["range"] == 0.3 and rec["seed"] == 1 and rec["success"]
    problem, scene = heldout_problem_named(space_named("panda"), "250/1")
    X = np.asarray(rec["path"])
    assert np.array_equal(X[0], problem.start) and np.array_equal(X[-1], problem.goal)
    assert float(arm_clearance(X, scene)) >= 0                 # the file's path, re-derived
    main(args)                                                 # the same try again: skipped, not re-run
    assert len((tmp_path / "arm_unsolved.jsonl").read_text().splitlines()) == 1


@pytest.mark.parametrize("args, why", [
    (["--out", "X"], "a benchmark log or --problems"),
    (["log.jsonl", "--problems", "250/1", "--out", "X"], "a benchmark log or --problems"),
    (["--problems", "250/1", "--range", "0.3", "--out", "X"], "--range needs --planner"),
    (["--problems", "250-1", "--planner", "BKPIECE1", "--out", "X"], "not env/pair"),
    (["--problems", "250/1", "--planner", "BKPIECE1", "--seeds", "a-b", "--out", "X"], "seeds 'a-b'"),
])
def test_bad_arguments_are_one_line_errors(args, why, capsys):
    main = runpy.run_path(str(SCRIPT))["main"]
    with pytest.raises(SystemExit):
        main(args)
    assert why in capsys.readouterr().err
