"""Every file the package writes goes through one atomic writer: a write that fails part-way
leaves the previous file whole and no temporary file behind."""
from __future__ import annotations

import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from lit_symplan.data.shards import atomic_write_bytes, atomic_write_json, atomic_write_text  # noqa: E402
from lit_symplan.report import plots  # noqa: E402


def test_a_failed_write_keeps_the_old_file(tmp_path):
    path = tmp_path / "summary.json"
    atomic_write_json(path, {"runs": 2})

    def half_then_fail(f):
        f.write(b'{"runs": ')
        raise KeyboardInterrupt          # killed mid-write

    with pytest.raises(KeyboardInterrupt):
        atomic_write_bytes(path, half_then_fail)
    assert json.loads(path.read_text()) == {"runs": 2}
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]    # no .tmp left


def test_text_and_json_round_trip(tmp_path):
    atomic_write_text(tmp_path / "sub" / "table.md", "| a |\n")         # makes the folder
    assert (tmp_path / "sub" / "table.md").read_text() == "| a |\n"
    atomic_write_json(tmp_path / "s.json", {"b": 1, "a": [1, 2]}, sort_keys=False, default=str)
    assert list(json.loads((tmp_path / "s.json").read_text())) == ["b", "a"]


def test_a_figure_is_written_whole_in_its_suffix_format(tmp_path):
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    plots.save(fig, tmp_path / "fig.png")
    assert (tmp_path / "fig.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    fig, ax = plt.subplots()
    plots.save(fig, tmp_path / "fig.svg")
    assert b"<svg" in (tmp_path / "fig.svg").read_bytes()[:500]
