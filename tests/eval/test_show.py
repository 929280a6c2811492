"""The 3D view colours paths by the dense check and marks the colliding segment."""
import numpy as np
import pytest
from eval_helpers import around_path, jump_path, wall_scene

from lit_symplan.cli.main import main as cli
from lit_symplan.eval.floors import PriorSampler
from lit_symplan.eval.protocol import evaluate_sampler, problem_set
from lit_symplan.eval.results import save_results
from lit_symplan.eval.show import scene_figure, segment_clearance


def test_segment_marking_finds_the_crossing():
    seg = segment_clearance(jump_path(), wall_scene())
    assert np.flatnonzero(seg < 0).tolist() == [31]          # only the segment across the wall
    assert (segment_clearance(around_path(), wall_scene()) >= 0).all()


def test_colours():
    fig = scene_figure(wall_scene(), np.stack([jump_path(), around_path()]), title="t")
    lines = [t for t in fig.data if t.type == "scatter3d" and t.mode == "lines" and t.name]
    cols = {t.name.split(" (")[0]: t.line.color for t in lines}
    assert cols == {"sample 0": "#d62728", "sample 1": "#2ca02c"}
    assert "1 free / 1 colliding" in fig.layout.title.text
    with pytest.raises(ValueError, match="unbatched"):
        scene_figure(wall_scene().to_numpy().repeat(2))


def test_show_cli(tmp_path, capsys):
    P, S = problem_set(envs=[250], pairs=2)
    save_results(tmp_path / "results.npz",
                 evaluate_sampler(PriorSampler(0.02), P, S, samples=3, progress=False))
    assert cli(["show", "--results", str(tmp_path / "results.npz"), "--query", "1", "--cdn"]) == 0
    html = (tmp_path / "query_1.html").read_text()
    assert "plotly" in html.lower() and "samples free" in capsys.readouterr().out
    assert cli(["show", "--results", str(tmp_path), "--query", "9"]) == 2
