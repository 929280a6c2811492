"""The README's Python example runs as written, from a directory that is not the checkout, and
prints its result (a newcomer's first contact with the API)."""
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def readme_example() -> str:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Plan from Python", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_readme_example_runs_anywhere_and_prints(tmp_path):
    code = readme_example()
    assert "shipped_checkpoint" in code and "print(" in code
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    assert re.fullmatch(r"\d+ of 20 samples are collision-free\n", out.stdout)


def test_an_unknown_shipped_checkpoint_is_one_clear_error():
    import pytest

    from lit_symplan import shipped_checkpoint
    assert shipped_checkpoint("best_cpu").is_file()
    with pytest.raises(FileNotFoundError, match="no shipped checkpoint 'nope' \\(shipped: .*best_cpu"):
        shipped_checkpoint("nope")
