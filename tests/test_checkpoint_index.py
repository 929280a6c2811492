"""The shipped checkpoints' index: one entry per .ckpt with its measured level, listed by
`python -m lit_symplan checkpoints`, docs/checkpoints.md is that listing, and every doc that names
a checkpoint below the floor says what it is."""
import re
import shutil
from pathlib import Path

import pytest
import yaml

from lit_symplan import presets
from lit_symplan.cli.checkpoints import table
from lit_symplan.cli.main import main as dispatch
from lit_symplan.presets import CHECKPOINT_DIR, checkpoint_index

ROOT = Path(__file__).resolve().parents[1]


def test_every_shipped_checkpoint_has_a_level_and_the_records_are_below_the_floor():
    index = checkpoint_index()
    assert set(index["checkpoints"]) == {p.stem for p in CHECKPOINT_DIR.glob("*.ckpt")}
    below = {n for n, e in index["checkpoints"].items() if not e["learns"]}
    assert below == {"reduced_cpu", "world_cpu", "world_recipe_cpu", "arm_base_yaw_local_cpu"}
    assert {"best_cpu", "reduced_recipe_cpu"} <= {n for n, e in index["checkpoints"].items()
                                                  if e["role"] == "planner" and e["learns"]}


def test_an_index_out_of_step_with_the_files_is_refused(tmp_path, monkeypatch):
    shutil.copy(CHECKPOINT_DIR / "index.yaml", tmp_path / "index.yaml")
    for name in checkpoint_index()["checkpoints"]:
        (tmp_path / f"{name}.ckpt").write_bytes(b"")
    monkeypatch.setattr(presets, "CHECKPOINT_DIR", tmp_path)
    monkeypatch.setattr(presets, "CHECKPOINT_INDEX", tmp_path / "index.yaml")
    assert checkpoint_index()                                      # the control: in step
    (tmp_path / "extra_cpu.ckpt").write_bytes(b"")
    with pytest.raises(ValueError, match="misses \\['extra_cpu'\\]"):
        checkpoint_index()
    (tmp_path / "extra_cpu.ckpt").unlink()
    doc = yaml.safe_load((tmp_path / "index.yaml").read_text())
    doc["checkpoints"]["best_cpu"]["free"] = 10.0                  # a "planner" below the floor
    (tmp_path / "index.yaml").write_text(yaml.safe_dump(doc))
    with pytest.raises(ValueError, match="best_cpu is a planner below the floor"):
        checkpoint_index()


def test_an_entry_is_judged_against_its_own_protocols_floor(tmp_path, monkeypatch):
    """The arm's entry is measured on the arm's problems: its floor (15.40) is the arm's, not the
    point mass's (16.20); a free rate between the two is above one and below the other."""
    shutil.copy(CHECKPOINT_DIR / "index.yaml", tmp_path / "index.yaml")
    for name in checkpoint_index()["checkpoints"]:
        (tmp_path / f"{name}.ckpt").write_bytes(b"")
    monkeypatch.setattr(presets, "CHECKPOINT_DIR", tmp_path)
    monkeypatch.setattr(presets, "CHECKPOINT_INDEX", tmp_path / "index.yaml")
    doc = yaml.safe_load((tmp_path / "index.yaml").read_text())
    assert doc["checkpoints"]["arm_base_yaw_local_cpu"]["protocol"] == "arm"
    assert doc["protocols"]["arm"]["floor"]["free"] < 16.0 < doc["floor"]["free"]
    doc["checkpoints"]["arm_base_yaw_local_cpu"]["free"] = 16.0
    (tmp_path / "index.yaml").write_text(yaml.safe_dump(doc))
    assert checkpoint_index()["checkpoints"]["arm_base_yaw_local_cpu"]["learns"]
    del doc["checkpoints"]["arm_base_yaw_local_cpu"]["protocol"]     # the control: the point mass's floor
    (tmp_path / "index.yaml").write_text(yaml.safe_dump(doc))
    assert not checkpoint_index()["checkpoints"]["arm_base_yaw_local_cpu"]["learns"]
    doc["checkpoints"]["arm_base_yaw_local_cpu"]["protocol"] = "arms"
    (tmp_path / "index.yaml").write_text(yaml.safe_dump(doc))
    with pytest.raises(ValueError,
                       match="names protocol 'arms', not one of \\['arm', 'pointmass', 'rigid'\\]"):
        checkpoint_index()


def test_the_command_lists_them_and_docs_checkpoints_is_its_table(capsys):
    assert dispatch(["checkpoints"]) == 0
    out = capsys.readouterr().out
    assert out.strip() == table(checkpoint_index())
    assert "| `reduced_cpu` | record |" in out and "**below**" in out and "16.20" in out
    assert "**below** (arm's)" in out and "15.40" in out                 # the arm's row, its own floor
    assert out.strip() in (ROOT / "docs" / "checkpoints.md").read_text()
    assert dispatch(["checkpoints", "--learns"]) == 0
    assert "reduced_cpu" not in capsys.readouterr().out.replace("reduced_recipe_cpu", "")


def _docs():
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def test_a_checkpoint_below_the_floor_says_what_it_is_wherever_a_doc_names_it():
    below = [n for n, e in checkpoint_index()["checkpoints"].items() if not e["learns"]]
    pattern = re.compile(r"\b(" + "|".join(below) + r")\b")
    missing = []
    for doc in _docs():
        if doc.name == "checkpoints.md":
            continue
        lines = doc.read_text().splitlines()
        for i, line in enumerate(lines):
            if pattern.search(line):
                near = " ".join(lines[max(0, i - 3): i + 4])
                if not re.search(r"record|baseline|below the floor|checkpoints\.md", near):
                    missing.append(f"{doc.relative_to(ROOT)}:{i + 1}: {line.strip()[:80]}")
    assert not missing, "named without saying what it is:\n" + "\n".join(missing)
