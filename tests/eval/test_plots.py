"""The report's figures: one line per cell with its seeds as a band, integer epochs, keyed panels."""
import numpy as np
import pytest

from lit_symplan.report import plots


def _run(cell, values):
    history = [{"epoch": e, "free": v} for e, v in enumerate(values, start=1)]   # as HeldoutFreeRate
    return {"cell": cell, "free": values[-1], "history": history}


def test_seed_band_is_mean_and_se_on_the_common_epochs():
    a, b = _run("a", [1.0, 3.0, 5.0])["history"], _run("a", [3.0, 5.0])["history"]
    e, mean, lo, hi = plots.seed_band([a, b])
    assert e.tolist() == [1, 2]                                   # epoch 3: one seed only, left out
    assert mean.tolist() == [2.0, 4.0]
    assert hi - mean == pytest.approx([1.0, 1.0])                 # std 1.414 (ddof 1) / sqrt 2
    e, mean, lo, hi = plots.seed_band([_run("a", [1.0, 2.0])["history"]])
    assert np.array_equal(lo, mean) and np.array_equal(hi, mean)  # one seed: no band


def test_epochs_figure_draws_a_line_per_cell_not_per_seed():
    runs = [_run("world", [1, 2, 3]), _run("world", [2, 3, 4]), _run("reduced", [5, 6, 7])]
    fig = plots.epochs(runs)
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["reduced (1 seed)", "world (2 seeds)"]
    assert len(ax.lines) == 2 and len(ax.collections) == 1         # one band: the cell with two seeds
    assert ax.lines[1].get_xdata().tolist() == [1, 2, 3]          # epochs trained, as recorded
    assert all(float(t).is_integer() for t in ax.get_xticks())
    colours = {tuple(line.get_color()) if not isinstance(line.get_color(), str) else line.get_color()
               for line in ax.lines}
    assert len(colours) == 2
    plots.plt.close(fig)


def test_teaser_keys_the_papers_marks_and_shows_a_zero_bar():
    runs = [{"cell": "world", "free": 0.0}, {"cell": "reduced", "free": 30.0}]
    fig = plots.teaser(runs)
    top = fig.axes[0]
    assert "paper" in [t.get_text() for t in top.get_legend().get_texts()]
    zero = [line for line in top.lines if list(line.get_xdata()) == [0.0] and line.get_marker() == "o"]
    assert zero                                                   # the 0.0 bar still has a mark
    plots.plt.close(fig)
