"""The orderings table: contrasts per seed with the paired bootstrap on shared resamples, seeds
matched by provenance, and verdicts by rules that can fail (each rule checked on both sides)."""
import numpy as np
import pytest
from run_fakes import fake_run

from lit_symplan.cli.main import main as cli
from lit_symplan.eval.bootstrap import paired_bootstrap
from lit_symplan.eval.orderings import CLAIMS, contrast_bootstrap, judge, verdict
from lit_symplan.eval.results import load_results
from lit_symplan.eval.runs import load_run
from lit_symplan.report.orderings_table import orderings_table


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    root = tmp_path_factory.mktemp("orderings")
    assert cli(["evaluate", "--planner", "straight", "--out", str(root / "straight"), "--no-progress",
                "--no-floors"]) == 0
    return root


@pytest.mark.parametrize("rule,bound,cases", [
    ("positive", 0, [((0.1, 2), "holds"), ((-1, 2), "undecided"), ((-2, -0.1), "contradicted")]),
    ("negative", 0, [((-2, -0.1), "holds"), ((-1, 1), "undecided"), ((0.1, 1), "contradicted")]),
    ("not_above", 0, [((-1, 2), "holds"), ((0.1, 2), "contradicted")]),
    ("small", 1, [((-0.5, 0.9), "holds"), ((0.5, 1.5), "undecided"), ((1.1, 3), "contradicted"),
                  ((-3, -1.1), "contradicted")]),
    ("at_most", 2.1, [((0, 2.0), "holds"), ((1, 3), "undecided"), ((2.2, 4), "contradicted")]),
])
def test_each_rule_can_hold_and_fail(rule, bound, cases):
    for (lo, hi), want in cases:
        assert judge(rule, lo, hi, bound) == want
    assert verdict(["holds", "holds"]) == "yes" and verdict(["contradicted"] * 2) == "no"
    assert verdict(["holds", "contradicted"]) == "undecided" and verdict([]) == "undecided"


def test_a_two_cell_contrast_is_the_paired_bootstrap(full, tmp_path):
    a = load_results(fake_run(full / "straight", tmp_path / "a", "reduced", 30.0))
    b = load_results(fake_run(full / "straight", tmp_path / "b", "world", 12.0))
    mine, ref = contrast_bootstrap([a], [b], n_boot=2000), paired_bootstrap(a, b, n_boot=2000)
    assert mine["diff"] == pytest.approx(ref["diff"]) == pytest.approx(18.0)
    assert np.allclose(mine["ci95"], ref["ci95"], atol=1e-9)          # same draws, same interval


def test_the_table_matches_seeds_and_reads_interactions(full, tmp_path):
    runs = [load_run(full / "straight")]
    rates = {"world": 10.0, "reduced": 30.0, "world_local": 40.0, "reduced_local": 50.0}
    for cell, free in rates.items():
        for seed in (0, 1):
            runs.append(load_run(fake_run(full / "straight", tmp_path / f"{cell}{seed}", cell, free + seed,
                                          seed=seed)))
    text = orderings_table(runs, lambda m: load_results(f"{m['dir']}/results.npz"), n_boot=500)
    row = {line.split("|")[1].strip(): line for line in text.splitlines() if line.startswith("| ")}
    frame = row["the frame beats the world frame by a large margin"]
    assert "seed 0: +20.00" in frame and "seed 1: +20.00" in frame and "| yes |" in frame
    inter = row["frame and local geometry are sub-additive"]          # (50-40) - (30-10) = -10
    # fake_run frees the first samples in query order, so the per-environment rates swing and the
    # interval of a four-cell contrast is wide: the rule cannot decide, and says so
    assert "seed 0: -10.00" in inter and "seed 1: -10.00" in inter and "| undecided |" in inter
    assert "| yes |" in row["the world model does not beat the straight line"]  # 10 < 16.2: it does not
    assert "not run" in row["DDPM shows the frame's gap"]
    assert len(row) == len(CLAIMS) + 1                                  # the header too
