"""benchmarks/geometry.py runs end to end on tiny sizes (a smoke test, not a timing)."""
import runpy
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "geometry.py"


def test_geometry_benchmark_runs(tmp_path, capsys):
    mod = runpy.run_path(str(SCRIPT))
    out = tmp_path / "bench.json"
    assert mod["main"](["--points", "2000", "--paths", "8", "--repeat", "1", "--threads", "1",
                        "--copy-mb", "8", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    for needle in ("pt/s", "path/s", "matmul f64 (peak)", "GB/s", "of peak"):
        assert needle in text
    import json
    res = json.loads(out.read_text())
    r = res["by_threads"]["1"]
    assert r["sdf_numba_pts_s"] > 0 and r["paths_torch_s"] > 0 and res["flops_per_point"] == 940
    with pytest.raises(SystemExit):
        mod["main"](["--points", "0"])
