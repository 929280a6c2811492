"""benchmarks/guidance_without_network.py on one environment: guidance alone lifts the bare
prior's free rate (the control that the learned rows of RESULTS.md 8.2 are read against)."""

import json
import runpy
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "guidance_without_network.py"


def test_guidance_control_runs_and_guidance_helps(tmp_path, capsys):
    mod = runpy.run_path(str(SCRIPT))
    rates = {}
    for w in ("0", "0.5"):
        assert (
            mod["main"](["--envs", "250", "--prior-modes", "8", "--weight", w, "--out", str(tmp_path / w)])
            == 0
        )
        rates[w] = json.loads(capsys.readouterr().out.strip().splitlines()[-1])["free"]
        m = json.loads((tmp_path / w / "metrics.json").read_text())
        assert m["queries"] == 10 and m["samples_per_query"] == 20
    assert rates["0.5"] > rates["0"] + 10, rates
