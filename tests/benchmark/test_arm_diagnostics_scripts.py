"""benchmarks/arm_failure_parts.py and arm_scene_swap.py, the two readings of RESULTS 13's arm
guidance: the failure parts partition the failing samples and re-derive the file's free flags (an
edited flag is refused), and the scene swap runs on the shipped arm checkpoint with a one-line error
for environments it cannot pair."""
import runpy
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pytorch_kinematics")
pytest.importorskip("pybullet_data")

from lit_symplan.cli.main import main as cli  # noqa: E402
from lit_symplan.eval.results import load_results, save_results  # noqa: E402

ROOT = Path(__file__).resolve().parents[2] / "benchmarks"


def test_failure_parts_partition_the_failures_and_refuse_an_edited_flag(tmp_path):
    out = tmp_path / "straight"
    assert cli(["evaluate", "--domain", "arm", "--planner", "straight", "--envs", "250-251", "--pairs", "3",
                "--no-floors", "--no-residual", "--no-progress", "--out", str(out)]) == 0
    parts = runpy.run_path(str(ROOT / "arm_failure_parts.py"))["parts"]
    r = parts(str(out / "results.npz"))
    d = load_results(out / "results.npz")
    assert r["not_free"] == int((~np.asarray(d["free"])).sum()) > 0
    # every failing sample fails on the scene, only on itself, or only on the limits: one of the three
    assert r["scene"] + r["self_only"] + r["limits_only"] == pytest.approx(1.0)
    # the negative control: a failing sample edited into a free one (flag and clearance agreeing)
    i = int(np.flatnonzero(~np.asarray(d["free"]).reshape(-1))[0])
    d["free"] = np.array(d["free"], copy=True)
    d["clearance"] = np.array(d["clearance"], dtype=np.float64, copy=True)
    d["free"].reshape(-1)[i] = True
    d["clearance"].reshape(-1)[i] = 0.01
    if "solved" in d:
        d["solved"] = np.array(d["solved"], copy=True)
        d["solved"].reshape(-1)[i] = True
    save_results(tmp_path / "edited.npz", d)
    with pytest.raises(ValueError, match="free flags differ"):
        parts(str(tmp_path / "edited.npz"))


def test_scene_swap_runs_on_the_shipped_arm_checkpoint(capsys):
    main = runpy.run_path(str(ROOT / "arm_scene_swap.py"))["main"]
    assert main(["--ckpt", "arm_base_yaw_local_cpu", "--envs", "26,27,28,29", "--pairs", "1",
                 "--samples", "2", "--steps", "2"]) == 0
    out = capsys.readouterr().out
    assert "true scene" in out and "true - swapped" in out and "over 4 queries" in out
    with pytest.raises(SystemExit, match="four different environments"):
        main(["--ckpt", "arm_base_yaw_local_cpu", "--envs", "26,26,28,29"])


def test_arm_hybrid_stages_splits_a_guided_arm_hybrid_beside_the_expert(tmp_path):
    """benchmarks/arm_hybrid_stages.py on two held-out queries: both planners solve both, the hybrid's
    split has the guidance and dense-check stages, and every record names its query."""
    import json
    main = runpy.run_path(str(ROOT / "arm_hybrid_stages.py"))["main"]
    out = tmp_path / "stages.json"
    assert main(["--ckpt", "arm_base_yaw_local_cpu", "--envs", "251", "--pairs", "2", "--batch", "2",
                 "--samples", "2", "--steps", "2", "--guidance-weight", "1", "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert {"guidance", "dense check", "trunk"} <= set(d["stages"]["hybrid"])
    assert "RRT-Connect + shortcut" in d["stages"]["expert"]
    for planner in ("hybrid", "expert"):
        recs = d["records"][planner]
        assert [(r["env"], r["pair"]) for r in recs] == [(251, 0), (251, 1)]
        assert all(r["solved"] for r in recs)
