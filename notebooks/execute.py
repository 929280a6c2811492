"""Execute the notebooks and store them with their outputs: `python notebooks/execute.py [NAME ...]`.

Each notebook runs headless (nbclient, one thread, working directory notebooks/) and is written
back atomically with its outputs and, in its metadata, the sha256 of its code cells' sources
(``lit_symplan.code_sha256``), so a check can tell stored outputs that the current code no
longer produces (tests/eval/test_notebooks.py): edit a code cell, rerun this script.
"""
from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

NB_DIR = Path(__file__).resolve().parent
NOTEBOOKS = ("walkthrough.ipynb", "figures.ipynb")


def code_sha256(nb) -> str:
    """The hash of the code cells' sources, in order (markdown edits leave outputs valid)."""
    h = hashlib.sha256()
    for c in nb.cells:
        if c.cell_type == "code":
            h.update(c.source.encode())
            h.update(b"\0")
    return h.hexdigest()


def execute(path: Path, timeout: int = 600):
    """The notebook at ``path`` executed in memory (raises on a failing cell)."""
    import nbformat
    from nbclient import NotebookClient
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=timeout, kernel_name="python3", record_timing=False,
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    nb.metadata.setdefault("lit_symplan", {})["code_sha256"] = code_sha256(nb)
    return nb


def main(argv=None) -> int:
    import nbformat
    names = list(argv if argv is not None else sys.argv[1:]) or list(NOTEBOOKS)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    os.environ.setdefault("WANDB_MODE", "offline")
    for name in names:
        path = NB_DIR / name
        if not path.is_file():
            raise SystemExit(f"error: no notebook {path}")
        print(f"executing {name} ...", file=sys.stderr, flush=True)
        nb = execute(path)
        tmp = path.with_suffix(".ipynb.tmp")
        nbformat.write(nb, tmp)
        os.replace(tmp, path)                          # atomic: a failed run leaves the old file
        print(f"wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
