"""An output root that cannot be a directory (a file of that name, a file above it) is refused in
one line naming it, by the lock every writing command takes first, not with a traceback."""
import pytest

from lit_symplan.data.lock import output_lock


@pytest.mark.parametrize("where", ["afile", "afile/below"])
def test_a_file_in_the_way_is_one_line(tmp_path, where):
    (tmp_path / "afile").write_text("x")
    with pytest.raises(ValueError, match=r"evaluate --out: cannot write under .*afile.*another output") as e:
        with output_lock(tmp_path / where, "evaluate --out"):
            pass
    assert "\n" not in str(e.value)
    if where == "afile":
        assert "it is a file, not a directory" in str(e.value)


def test_evaluate_out_naming_a_file_exits_2_with_one_line(tmp_path, monkeypatch, capsys):
    from lit_symplan.cli.main import main
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("x")
    assert main(["evaluate", "--planner", "straight", "--envs", "250", "--pairs", "1", "--no-floors",
                 "--no-progress", "--out", "afile"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: evaluate --out: cannot write under afile") and len(err.splitlines()) == 1
    assert (tmp_path / "afile").read_text() == "x"


def test_control_a_fresh_root_is_made_and_locked(tmp_path):
    with output_lock(tmp_path / "a" / "b", "generate") as root:
        assert root.is_dir() and (root / ".lock").is_file()
