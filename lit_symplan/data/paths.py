"""Paths a command derives from a config stay under its output root.

A grid's ``name``, its cells, its varied values and its evaluation names become file and folder
names under the grid's ``out``; each must be a plain name (one path component: no separator, not
``.`` or ``..``) and every path built from them must resolve (symlinks followed) inside the root,
so neither ``../escape``, an absolute path nor a symlinked folder can put a write elsewhere.
"""
from __future__ import annotations

import os
from pathlib import Path


def plain_name(value, what: str) -> str:
    """``str(value)`` when it is one plain path component, else a one-line ValueError naming it."""
    s = str(value)
    if (not s or s in (".", "..") or "/" in s or "\\" in s or "\0" in s or os.path.isabs(s)
            or s != s.strip()):
        raise ValueError(f"{what} {value!r} must be a plain name (no path separator, not '.' or '..', "
                         f"no surrounding spaces): it becomes a file name under the output root")
    return s


def relative_parts(value, what: str) -> str:
    """A relative path of plain names (``rigid/world``), else a one-line ValueError."""
    s = str(value)
    if not s or os.path.isabs(s) or "\\" in s:
        raise ValueError(f"{what} {value!r} must be a relative name such as rigid/world")
    for part in s.split("/"):
        plain_name(part, what)
    return s


def inside(root, path, what: str = "path") -> Path:
    """``path`` after checking it resolves (symlinks followed) to ``root`` or below it."""
    root_real, real = Path(os.path.realpath(root)), Path(os.path.realpath(path))
    if real != root_real and root_real not in real.parents:
        raise ValueError(f"{what} {path} resolves to {real}, outside its output root {root_real}")
    return Path(path)
