"""benchmarks/device_check.py --tiny: the GPU check's whole pipeline at tiny scale on the CPU
(generate, fit world and reduced, evaluate both, one JSON), so the GPU path is not dead code."""
import json
import runpy
import stat
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "benchmarks"


@pytest.fixture(scope="module")
def device_check():
    return runpy.run_path(str(BENCH / "device_check.py"))


def test_tiny_device_check_runs_every_stage(device_check, tmp_path):
    out = tmp_path / "check.json"
    assert device_check["main"](["--tiny", "--out", str(out), "--work", str(tmp_path / "work")]) == 0
    r = json.loads(out.read_text())
    assert r["ok"] and r["tiny"] and r["device"]["device"].startswith("cpu")
    assert list(r["stages"]) == ["gpu_tests", "generate", "fit_world", "fit_reduced", "evaluate_world",
                                 "evaluate_reduced"]
    assert r["stages"]["gpu_tests"] == {"ok": True, "skipped": "--tiny"}
    for cell in ("world", "reduced"):
        fit, ev = r["stages"][f"fit_{cell}"], r["stages"][f"evaluate_{cell}"]
        assert fit["ok"] and fit["samples"] == fit["steps"] * fit["batch_size"] == 48
        assert Path(fit["ckpt"]).is_file()
        assert ev["ok"] and ev["queries"] == 2 and ev["samples_per_query"] == 2 and 0 <= ev["free"] <= 100
        assert ev["precision"] in ("bf16", "32")
        assert (Path(ev["out"]) / "metrics.json").is_file()
        assert r["summary"][cell]["free"] == ev["free"]


def test_a_failed_stage_is_recorded_and_its_dependents_skipped(device_check, tmp_path, monkeypatch):
    out = tmp_path / "check.json"
    main = device_check["main"]
    # a data directory that cannot be created: generate fails, fit and evaluate are skipped
    (tmp_path / "work").mkdir()
    (tmp_path / "work" / "data").write_text("not a directory")
    monkeypatch.setenv("DEVICE_CHECK_TINY", "1")                 # the environment's way to say --tiny
    assert main(["--out", str(out), "--work", str(tmp_path / "work")]) == 1
    r = json.loads(out.read_text())
    gen = r["stages"]["generate"]
    assert r["tiny"] and not r["ok"] and not gen["ok"] and gen["error"]
    assert r["stages"]["fit_world"] == {"ok": False, "skipped": "needs generate"}
    assert r["stages"]["evaluate_reduced"] == {"ok": False, "skipped": "needs fit_reduced"}


def test_bad_flags_and_the_shell_wrapper(device_check, monkeypatch, capsys):
    with pytest.raises(SystemExit):
        device_check["main"](["--tiny", "--budget", "0"])
    import torch
    if not torch.cuda.is_available():
        monkeypatch.setenv("DEVICE_CHECK_TINY", "0")
        with pytest.raises(SystemExit):
            device_check["main"]([])
        assert "no CUDA device here" in capsys.readouterr().err
    sh = BENCH / "device_check.sh"
    assert sh.stat().st_mode & stat.S_IXUSR and "benchmarks/device_check.py" in sh.read_text()
