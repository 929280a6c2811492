"""benchmarks/roofline.py runs end to end on tiny sizes (a smoke test, not a timing)."""
import json
import runpy
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "roofline.py"


def test_roofline_runs(tmp_path, capsys):
    mod = runpy.run_path(str(SCRIPT))
    out = tmp_path / "roofline.json"
    assert mod["main"](["--scales", "tiny", "--batch", "4", "--steps", "1", "--warmup", "0", "--queries", "1",
                        "--matmul", "64", "--matmul-repeats", "1", "--json", str(out)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-1].startswith("roofline: peak bf16 ") and "tiny query bf16" in lines[-1]
    res = json.loads(out.read_text())
    assert set(res["peak_gflop_per_s"]) == {"bf16", "32"}
    assert {(r["what"].split()[0], r["precision"]) for r in res["rows"]} == {
        ("train", "bf16"), ("train", "32"), ("query", "bf16"), ("query", "32")}
    for r in res["rows"]:
        assert r["gflop"] > 0 and r["ms"] > 0
        # the fraction of peak and the roofline multiple are one measurement, read two ways
        assert r["fraction_of_peak"] * r["times_roofline"] == pytest.approx(1.0)
    q = {r["precision"]: r["gflop"] for r in res["rows"] if r["what"].startswith("query")}
    assert q["bf16"] == pytest.approx(q["32"], rel=1e-6)   # the count does not depend on the precision
    for r in res["rows"]:                                  # the memo saves the encoder's 7 later steps
        if r["what"].startswith("query"):
            assert r["gflop_encoder_every_step"] > r["gflop"]


def test_roofline_rejects_bad_counts():
    mod = runpy.run_path(str(SCRIPT))
    with pytest.raises(SystemExit):
        mod["main"](["--steps", "0"])
