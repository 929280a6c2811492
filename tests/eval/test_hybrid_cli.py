"""evaluate --planner hybrid, evaluate --guidance-weight and compare-planners, end to end on a
few held-out problems with the tiny checkpoint (whose samples rarely are free, so the repair and
the fallback do the work)."""

import json

import numpy as np
import pytest

from lit_symplan.cli.main import main as cli

FEW = ["--envs", "250", "--pairs", "3", "--no-progress"]


def test_evaluate_hybrid_records_stages_and_solves_everything(tiny_ckpt, tmp_path, capsys):
    out = tmp_path / "hybrid"
    assert (
        cli(
            [
                "evaluate",
                "--planner",
                "hybrid",
                "--ckpt",
                str(tiny_ckpt),
                "--hybrid-samples",
                "4",
                "--hybrid-temperature",
                "0.5",
                "--hybrid-polish",
                "10",
                "--steps",
                "2",
                "--out",
                str(out),
                "--no-floors",
                *FEW,
            ]
        )
        == 0
    )
    m = json.loads((out / "metrics.json").read_text())
    assert m["free"] == 100.0 and m["kind"] == "classical" and m["cell"] == "hybrid"
    assert m["config"]["hybrid"]["samples"] == 4 and m["config"]["hybrid"]["guidance"] is None
    assert m["config"]["hybrid"]["temperature"] == 0.5 and m["config"]["hybrid"]["polish_iters"] == 10
    assert "guidance" not in m["config"] and m["ckpt"] == str(tiny_ckpt)
    q = json.loads((out / "queries.json").read_text())
    assert len(q) == 3 and all(r["solved"] and r["stage"] in ("learned", "repair", "fallback") for r in q)
    assert all(r["length"] > 0 and r["clearance"] >= 0 and r["roughness"] >= 0 for r in q)
    assert all(("polished" in r) == (r["stage"] != "fallback") for r in q)    # the expert's path is refined
    assert sum(m["stages"]["share"].values()) == pytest.approx(100.0)
    d = np.load(out / "results.npz")
    assert np.allclose([r["seconds"] for r in q], d["seconds"])
    assert cli(["evaluate", "--recheck", str(out)]) == 0


def test_evaluate_with_guidance_is_recorded_and_named(tiny_ckpt, tmp_path):
    out = tmp_path / "guided"
    assert (
        cli(
            [
                "evaluate",
                "--ckpt",
                str(tiny_ckpt),
                "--guidance-weight",
                "0.5",
                "--guidance-final-steps",
                "2",
                "--samples",
                "2",
                "--steps",
                "2",
                "--out",
                str(out),
                "--no-floors",
                "--no-residual",
                *FEW,
            ]
        )
        == 0
    )
    m = json.loads((out / "metrics.json").read_text())
    assert m["config"]["guidance"] == {
        "cost": "collision_hinge",
        "weight": 0.5,
        "schedule": "constant",
        "final_steps": 2,
        "margin": 0.04,
        "midpoints": True,
        "compiled": True,
        "smoothing": 16.0,
        "clip": None,
        "limits": 0.0,
        "limits_margin": 0.05,
        "self_contact": False,
    }
    assert m["planner_name"].endswith("+guided")


def test_compare_planners_interleaved_matches_separate_runs(tiny_ckpt, tmp_path, capsys):
    out = tmp_path / "cmp"
    names = ["hybrid", "hybrid+guided", "rrt_connect", "straight"]
    assert (
        cli(
            [
                "compare-planners",
                "--ckpt",
                str(tiny_ckpt),
                "--planners",
                *names,
                "--guidance-weight",
                "0.5",
                "--guidance-final-steps",
                "2",
                "--hybrid-samples",
                "3",
                "--steps",
                "2",
                "--out",
                str(out),
                *FEW,
            ]
        )
        == 0
    )
    table = capsys.readouterr().out
    assert "| hybrid | 100.0 |" in table and "| hybrid+guided | 100.0 |" in table
    assert "| rrt_connect | 100.0 |" in table and "| straight |" in table
    assert (out / "table.md").read_text().strip() == table.strip()
    for n in names:
        m = json.loads((out / n / "metrics.json").read_text())
        assert m["tags"]["interleaved_with"] == names
        assert cli(["evaluate", "--recheck", str(out / n)]) == 0
    plain, guided = (json.loads((out / n / "metrics.json").read_text())["config"] for n in names[:2])
    assert plain["hybrid"]["guidance"] is None and "guidance" not in plain
    assert guided["guidance"]["weight"] == 0.5 and guided["hybrid"]["guidance"]["weight"] == 0.5
    assert "stages" in json.loads((out / "hybrid" / "metrics.json").read_text())
    assert plain["batch"] == 1
    # --batch: the hybrid samples blocks of queries at once; the classical rows are unchanged
    blk = tmp_path / "blk"
    assert cli(["compare-planners", "--ckpt", str(tiny_ckpt), "--planners", "hybrid", "rrt_connect",
                "--hybrid-samples", "3", "--steps", "2", "--batch", "3", "--out", str(blk), *FEW]) == 0
    capsys.readouterr()
    hb = json.loads((blk / "hybrid" / "metrics.json").read_text())
    assert hb["config"]["batch"] == 3 and hb["free"] == 100.0
    assert json.loads((blk / "rrt_connect" / "metrics.json").read_text())["config"]["batch"] == 1
    assert cli(["evaluate", "--recheck", str(blk / "hybrid")]) == 0
    assert np.array_equal(np.load(blk / "rrt_connect" / "results.npz")["samples"],
                          np.load(out / "rrt_connect" / "results.npz")["samples"])
    # the same paths as a separate evaluate run (rng per query seeded alike; only the clock differs)
    sep = tmp_path / "rrt"
    assert cli(["evaluate", "--planner", "rrt_connect", "--out", str(sep), "--no-floors", *FEW]) == 0
    assert np.array_equal(
        np.load(sep / "results.npz")["samples"], np.load(out / "rrt_connect" / "results.npz")["samples"]
    )


@pytest.mark.parametrize(
    "argv,message",
    [
        (["evaluate", "--planner", "hybrid"], "--planner hybrid needs --ckpt"),
        (
            ["evaluate", "--planner", "rrt_connect", "--ckpt", "x.ckpt"],
            "--ckpt goes with --planner hybrid only",
        ),
        (
            ["evaluate", "--planner", "rrt_connect", "--guidance-weight", "1"],
            "--guidance-weight needs a learned sampler",
        ),
        (["evaluate"], "one of --ckpt, --planner or --recheck is required"),
        (
            ["evaluate", "--planner", "hybrid", "--ckpt", "x.ckpt", "--frame-averaging", "4"],
            "--frame-averaging is for --ckpt alone",
        ),
        (["evaluate", "--recheck", "r.npz", "--ckpt", "x.ckpt"], "--recheck takes no --ckpt"),
        (["compare-planners", "--planners", "hybrid"], "the hybrid planner needs --ckpt"),
        (["compare-planners", "--planners", "rrt_connect", "nope"], "unknown planner 'nope'"),
        (["compare-planners", "--planners", "straight", "straight"], "lists a planner twice"),
        (["compare-planners", "--planners", "straight", "--guidance-weight", "1"], "add it to --planners"),
        (
            ["compare-planners", "--planners", "hybrid+guided", "--ckpt", "x.ckpt"],
            "hybrid+guided needs --guidance-weight",
        ),
        (["compare-planners", "--planners", "straight", "--ckpt", "x.ckpt"], "--ckpt is the hybrid's"),
        (["compare-planners", "--planners", "straight", "--batch", "0"], "--batch must be >= 1"),
    ],
)
def test_bad_combinations_are_one_line_errors(argv, message, capsys):
    assert cli(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_bad_guidance_values_are_one_line_errors(tiny_ckpt, capsys):
    assert cli(["evaluate", "--ckpt", str(tiny_ckpt), "--guidance-weight", "-1", *FEW]) == 2
    assert "guidance weight must be a finite number >= 0" in capsys.readouterr().err
    assert (
        cli(["evaluate", "--planner", "hybrid", "--ckpt", str(tiny_ckpt), "--hybrid-samples", "0", *FEW]) == 2
    )
    assert "samples must be an integer >= 1" in capsys.readouterr().err


def test_a_second_compare_planners_on_one_out_is_refused(tmp_path, capsys):
    from lit_symplan.data.lock import output_lock, read_holder
    out = tmp_path / "cmp"
    args = ["compare-planners", "--planners", "straight", "--steps", "1", "--out", str(out), *FEW]
    with output_lock(out, "compare-planners --out"):
        assert cli(args) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and "is being written by `compare-planners --out`" in err
        assert not (out / "table.md").exists()
    assert cli(args) == 0 and (out / "table.md").exists()          # control: the lock is free again
    assert read_holder(out) == {}
