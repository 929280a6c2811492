"""The notebooks execute headless (nbclient) on tiny settings, and are stored with the outputs
their current code produces (notebooks/execute.py writes both)."""
import importlib.util
from pathlib import Path

import nbformat
import pytest

NB_DIR = Path(__file__).resolve().parents[2] / "notebooks"
NAMES = ["walkthrough.ipynb", "figures.ipynb"]
_spec = importlib.util.spec_from_file_location("nb_execute", NB_DIR / "execute.py")
nb_execute = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(nb_execute)


def stored_output_problems(nb) -> list[str]:
    """Why a stored notebook's outputs are not those of its current code ([] when they are)."""
    problems = []
    stored = nb.metadata.get("lit_symplan", {}).get("code_sha256")
    if stored != nb_execute.code_sha256(nb):
        problems.append("code changed since its outputs were stored: run python notebooks/execute.py")
    code = [c for c in nb.cells if c.cell_type == "code"]
    if any(c.execution_count is None for c in code):
        problems.append("a code cell was never executed")
    if any(o.output_type == "error" for c in code for o in c.get("outputs", [])):
        problems.append("a stored output is an error")
    if not any(c.get("outputs") for c in code):
        problems.append("no outputs stored")
    return problems


@pytest.mark.parametrize("name", NAMES)
def test_the_stored_outputs_are_those_of_the_current_code(name):
    nb = nbformat.read(NB_DIR / name, as_version=4)
    assert stored_output_problems(nb) == []
    edited = nbformat.from_dict(nb)                      # control: an edited cell is caught
    next(c for c in edited.cells if c.cell_type == "code").source += "\nx = 1"
    assert "code changed" in stored_output_problems(edited)[0]
    cleared = nbformat.from_dict(nb)                     # control: outputs stripped are caught
    for c in cleared.cells:
        if c.cell_type == "code":
            c.outputs, c.execution_count = [], None
    assert len(stored_output_problems(cleared)) == 2


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_notebook_executes(name, monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    monkeypatch.setenv("NUMBA_NUM_THREADS", "1")
    nb = nb_execute.execute(NB_DIR / name, timeout=240)
    assert stored_output_problems(nb) == []
