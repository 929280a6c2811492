"""benchmarks/roofline.py runs end to end on tiny sizes (a smoke test, not a timing)."""
import json
import runpy
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "roofline.py"


def test_roofline_runs(tmp_path, capsys):
    mod = runpy.run_path(str(SCRIPT))
    out = tmp_path / "roofline.json"
    assert mod["main"](["--scales", "tiny", "--precisions", "bf16", "32", "--batch", "4", "--steps", "1",
                        "--warmup", "0", "--queries", "1", "--matmul", "64", "--matmul-repeats", "1",
                        "--json", str(out)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-1].startswith("roofline: CPU ") and "tiny query bf16" in lines[-1]
    res = json.loads(out.read_text())
    assert set(res["peak_gflop_per_s"]) == {"bf16", "32"}
    assert res["machine"]["cpu"].startswith("CPU ") and res["native"]["precisions"][0] == "32"
    native = res["native"]["gflop_per_s"]
    assert native == max(res["peak_gflop_per_s"][p] for p in res["native"]["precisions"])
    assert res["targets"] == []                             # the tiny scale has no target
    assert {(r["what"].split()[0], r["precision"]) for r in res["rows"]} == {
        ("train", "bf16"), ("train", "32"), ("query", "bf16"), ("query", "32")}
    for r in res["rows"]:
        assert r["gflop"] > 0 and r["ms"] > 0
        # the fraction of peak and the roofline multiple are one measurement, read two ways
        assert r["fraction_of_peak"] * r["times_roofline"] == pytest.approx(1.0)
        assert r["gflop_per_s"] / native == pytest.approx(r["fraction_of_native"])   # re-derived
    q = {r["precision"]: r["gflop"] for r in res["rows"] if r["what"].startswith("query")}
    assert q["bf16"] == pytest.approx(q["32"], rel=1e-6)   # the count does not depend on the precision
    for r in res["rows"]:                                  # the memo saves the encoder's 7 later steps
        if r["what"].startswith("query"):
            assert r["gflop_encoder_every_step"] > r["gflop"]


def test_the_native_rate_is_measured_even_when_not_asked_for(tmp_path):
    """--precisions bf16 alone still measures fp32 (always native), so the targets have their rate."""
    mod = runpy.run_path(str(SCRIPT))
    out = tmp_path / "r.json"
    assert mod["main"](["--scales", "tiny", "--precisions", "bf16", "--batch", "4", "--steps", "1",
                        "--warmup", "0", "--queries", "1", "--matmul", "64", "--matmul-repeats", "1",
                        "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert "32" in res["peak_gflop_per_s"] and {r["precision"] for r in res["rows"]} == {"bf16"}


def test_targets_are_judged_against_their_thresholds():
    mod = runpy.run_path(str(SCRIPT))
    rows = [{"scale": "cpu", "what": "query 20x8", "precision": "32", "times_native_roofline": 3.4},
            {"scale": "cpu", "what": "train b128", "precision": "32", "fraction_of_native": 0.43},
            {"scale": "cpu", "what": "train b128", "precision": "bf16", "fraction_of_native": 0.20},
            {"scale": "paper", "what": "query 20x8", "precision": "32", "times_native_roofline": 1.7},
            {"scale": "paper", "what": "query 20x8", "precision": "bf16", "times_native_roofline": 9.0},
            {"scale": "paper", "what": "train b128", "precision": "32", "fraction_of_native": 0.49}]
    got = {v["target"]: (v["met"], v["precision"]) for v in mod["verdicts"](rows, "32")}
    assert got == {"cpu query <= 3x roofline": (False, "32"), "cpu train >= 40% of rate": (True, "32"),
                   "paper query <= 2x roofline": (True, "32"), "paper train >= 50% of rate": (False, "32")}
    bf = {v["target"]: v["met"] for v in mod["verdicts"](rows, "bf16")}   # the default precision decides
    assert bf["paper query <= 2x roofline"] is False


def test_roofline_rejects_bad_counts():
    mod = runpy.run_path(str(SCRIPT))
    with pytest.raises(SystemExit):
        mod["main"](["--steps", "0"])
