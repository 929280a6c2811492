"""The arm's documented pipeline with the default logger (W&B offline, the dashboard on): the tiny
preset generated, one epoch of ``fit`` on the base-yaw cell with the held-out free rate and its 3D
views (the end effector's path), a checkpoint, then guided evaluation, the fast-hybrid settings
(samples, temperature, polish) and ``show`` on the arm's results."""
import pytest

pytest.importorskip("pytorch_kinematics")
pytest.importorskip("pybullet_data")
pytest.importorskip("wandb")

import base64  # noqa: E402
import json  # noqa: E402

import numpy as np  # noqa: E402

from lit_symplan.cli.main import main as cli  # noqa: E402
from lit_symplan.eval.results import load_results  # noqa: E402
from lit_symplan.eval.show import query_figure  # noqa: E402
from lit_symplan.geometry.spaces import ArmJoints  # noqa: E402

CELLS = "configs/cells/arm"
EVAL = ["--envs", "250", "--pairs", "2", "--no-progress", "--no-floors"]


def coords(v) -> np.ndarray:
    """A plotly JSON coordinate array: a list, or plotly's base64 typed array."""
    if isinstance(v, dict):
        return np.frombuffer(base64.b64decode(v["bdata"]), dtype=v["dtype"])
    return np.asarray(v, np.float64)


@pytest.mark.slow
def test_fit_with_the_default_logger_then_guided_evaluation_the_fast_hybrid_and_show(arm_tiny, tmp_path,
                                                                                      monkeypatch):
    monkeypatch.setenv("WANDB_MODE", "offline")
    data, root = arm_tiny, tmp_path / "runs"                # the tiny preset, generated (conftest.py)
    assert cli(["fit", "--config", f"{CELLS}/base_yaw.yaml", "--config", f"{CELLS}/scale_tiny.yaml",
                "--data.root", str(data), "--trainer.max_epochs", "1",
                "--trainer.enable_progress_bar", "false", "--trainer.default_root_dir", str(root)]) == 0
    ckpt = sorted(root.glob("lit_symplan/*/checkpoints/last.ckpt"))      # where fit writes (docs/arm.md)
    assert len(ckpt) == 1
    curve = json.loads(sorted(root.rglob("heldout_curve.json"))[0].read_text())     # the run's own directory
    assert curve[0]["epoch"] == 1 and 0 <= curve[0]["free"] <= 100
    views = sorted(root.glob("wandb/offline-run-*/files/media/plotly/heldout/samples_3d_*.plotly.json"))
    assert len(views) == 5                                             # the query and four views
    lines = [t for t in json.loads(views[0].read_text())["data"] if t.get("mode") == "lines"
             and str(t.get("name", "")).startswith("sample")]
    assert lines and all(len(coords(t["x"])) == 64 for t in lines)     # a path of 64 end-effector points

    guided = tmp_path / "guided"
    assert cli(["evaluate", "--ckpt", str(ckpt[0]), *EVAL, "--samples", "2", "--steps", "2",
                "--guidance-weight", "1", "--out", str(guided)]) == 0
    m = json.loads((guided / "metrics.json").read_text())
    assert m["state_space"] == "panda" and m["config"]["guidance"]["weight"] == 1.0
    assert m["planner_name"].endswith("+guided")
    assert cli(["evaluate", "--recheck", str(guided / "results.npz")]) == 0

    hybrid = tmp_path / "hybrid"
    assert cli(["evaluate", "--planner", "hybrid", "--ckpt", str(ckpt[0]), *EVAL, "--steps", "2",
                "--hybrid-samples", "2", "--hybrid-temperature", "0.5", "--hybrid-polish", "3",
                "--out", str(hybrid)]) == 0
    h = json.loads((hybrid / "metrics.json").read_text())["config"]["hybrid"]
    assert (h["samples"], h["temperature"], h["polish_iters"], h["repair_from"]) == (2, 0.5, 3, 3)
    stages = {q["stage"] for q in json.loads((hybrid / "queries.json").read_text())}
    assert stages <= {"learned", "repair", "fallback"}

    html = tmp_path / "q0.html"
    assert cli(["show", "--results", str(guided), "--query", "0", "--out", str(html)]) == 0
    assert html.stat().st_size > 1000
    d = load_results(guided / "results.npz")
    fig = query_figure(d, 0)
    start = next(t for t in fig.data if t.name == "start")
    want = ArmJoints().view_points(d["start"][0])                      # the end effector at the start
    assert np.allclose([start.x[0], start.y[0], start.z[0]], want)
    body = next(t for t in fig.data if t.name == "start body")
    assert len(body.x) == ArmJoints().geometry_point_count
