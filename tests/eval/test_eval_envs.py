"""evaluate --envs: environments exist, appear once, and seen ones are asked for and labelled."""

import pytest

from lit_symplan.cli.main import main as cli
from lit_symplan.eval.runs import load_run, on_heldout_problems
from lit_symplan.report.report import render
from lit_symplan.report.table import floors_table


def _eval(out, *args):
    return cli(["evaluate", "--planner", "straight", "--pairs", "1", "--no-progress", "--no-floors",
                "--out", str(out), *args])


@pytest.mark.parametrize("envs,match", [("298-300", "env 300, outside 0..299"), ("310", "env 310"),
                                        ("250,250,251", "env 250 is listed twice")])
def test_envs_out_of_range_or_twice_are_refused(tmp_path, capsys, envs, match):
    assert _eval(tmp_path / "x", "--envs", envs) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0]
    assert not (tmp_path / "x").exists()
    assert _eval(tmp_path / "ok", "--envs", "298-299") == 0          # control: the same call, valid envs


def test_seen_envs_need_the_flag_and_are_labelled(tmp_path, capsys):
    assert _eval(tmp_path / "seen", "--envs", "0-1") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--seen-envs" in err[0]
    assert "environment 0 is a training/validation environment" in err[0]
    assert not (tmp_path / "seen").exists()
    assert _eval(tmp_path / "seen", "--envs", "0-1", "--seen-envs") == 0
    assert _eval(tmp_path / "held", "--envs", "250-251") == 0
    seen, held = load_run(tmp_path / "seen"), load_run(tmp_path / "held")
    assert seen["config"]["scenes"] == "seen" and held["config"]["scenes"] == "heldout"
    assert not on_heldout_problems(seen) and on_heldout_problems(held)
    report = render([held, seen])
    assert f"`{seen['dir']}`" in report
    seen_line = report.split(f"`{seen['dir']}`")[1].split("\n")[0]
    held_line = report.split(f"`{held['dir']}`")[1].split("\n")[0]
    assert "**other problems** (seen environments, 2 queries" in seen_line
    # held-out environments but 2 of the protocol's 500 queries: a subset, never the paper's tables
    assert "**other problems** (subset of the held-out protocol, 2 queries" in held_line
    assert "| straight | subset of the held-out protocol, 2 queries |" in report


def test_training_pairs_imply_seen_envs(tmp_path):
    assert _eval(tmp_path / "own", "--envs", "0-0", "--training-pairs") == 0
    m = load_run(tmp_path / "own")
    assert m["config"]["pairs_from"] == "training" and m["config"]["scenes"] == "seen"
    assert m["queries"] == 1 and not on_heldout_problems(m)


def test_a_seen_label_hides_the_paper_numbers():
    held = {"cell": "straight", "kind": "classical", "free": 1.0, "best_of_k": 1.0, "queries": 500,
            "environments": 50, "config": {"envs": "250-299", "clutter": None}}
    seen = {**held, "config": {**held["config"], "scenes": "seen"}}
    pairs = {**held, "config": {**held["config"], "pairs_from": "training"}}
    assert on_heldout_problems(held) and not on_heldout_problems(seen) and not on_heldout_problems(pairs)
    paper_free = floors_table([held]).splitlines()[2].split("|")[3].strip()
    assert paper_free != "-"                              # control: a held-out row has the paper's
    for m in (seen, pairs):
        row = floors_table([m]).splitlines()[2]
        assert row.split("|")[3].strip() == "-" and "NOT held-out" in row
    assert not on_heldout_problems({**held, "config": {"envs": "250,250"}})   # an unparsable record
