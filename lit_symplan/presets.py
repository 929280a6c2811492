"""The package's own files: the YAML presets and the shipped checkpoints.

Both live inside the package (``lit_symplan/configs``, ``lit_symplan/checkpoints``; a clone has
``configs`` and ``checkpoints`` at its root as links to them) and are found through
``importlib.resources``, so an installed wheel has them too. A preset is named as the docs name
it, ``configs/cells/world.yaml``: a file of that path in the working directory (a user's own
config, or a clone's root) wins; otherwise the packaged preset of that name is used, so every
documented command also runs from an empty directory.
"""
from __future__ import annotations

from importlib.resources import files
from pathlib import Path

PACKAGE_DIR = Path(str(files("lit_symplan")))
CONFIG_DIR = PACKAGE_DIR / "configs"            # the YAML presets
CHECKPOINT_DIR = PACKAGE_DIR / "checkpoints"    # the shipped checkpoints
_PREFIX = "configs/"


def packaged_preset(path) -> Path | None:
    """The packaged file a preset name refers to (``configs/x.yaml`` or ``x.yaml`` under the presets),
    or None when there is none."""
    name = str(path).replace("\\", "/")
    if Path(name).is_absolute():
        return None
    name = name[len(_PREFIX):] if name.startswith(_PREFIX) else name
    cand = CONFIG_DIR / name
    return cand if cand.is_file() else None


def find_config(path) -> Path:
    """``path`` when that file exists, else the packaged preset of that name; FileNotFoundError
    naming both places otherwise."""
    p = Path(path)
    if p.is_file():
        return p
    packaged = packaged_preset(path)
    if packaged is not None:
        return packaged
    raise FileNotFoundError(f"config {path} not found (neither a file here nor a packaged preset under "
                            f"{CONFIG_DIR}; list them with `python -m lit_symplan presets`)")


def presets() -> list[str]:
    """Every packaged preset, as the name that finds it (``configs/cells/world.yaml``)."""
    return sorted(_PREFIX + p.relative_to(CONFIG_DIR).as_posix() for p in CONFIG_DIR.rglob("*.yaml"))


def checkpoint_path(value) -> Path:
    """A checkpoint a command or ``Planner.from_checkpoint`` is given: the file when it exists,
    else the shipped checkpoint it names (``best_cpu``, ``best_cpu.ckpt`` or
    ``checkpoints/best_cpu.ckpt``, as the docs write it), else FileNotFoundError in one line
    naming the shipped ones. A directory is returned as it is (its reader says it is one)."""
    p = Path(value)
    if p.exists():
        return p
    name = str(value).replace("\\", "/")
    for prefix in ("lit_symplan/checkpoints/", "checkpoints/"):
        name = name[len(prefix):] if name.startswith(prefix) else name
    stem = name[:-len(".ckpt")] if name.endswith(".ckpt") else name
    if "/" not in stem and (CHECKPOINT_DIR / f"{stem}.ckpt").is_file():
        return CHECKPOINT_DIR / f"{stem}.ckpt"
    known = sorted(c.stem for c in CHECKPOINT_DIR.glob("*.ckpt"))
    raise FileNotFoundError(f"checkpoint {value} does not exist (neither a file here nor a shipped "
                            f"checkpoint; shipped: {', '.join(known) or 'none'})")


def shipped_checkpoint(name: str = "best_cpu") -> Path:
    """The path of a checkpoint shipped with the package (``checkpoints/<name>.ckpt``)."""
    path = CHECKPOINT_DIR / f"{name}.ckpt"
    if not path.is_file():
        known = sorted(p.stem for p in CHECKPOINT_DIR.glob("*.ckpt"))
        raise FileNotFoundError(f"no shipped checkpoint {name!r} (shipped: {', '.join(known) or 'none'})")
    return path


CHECKPOINT_INDEX = CHECKPOINT_DIR / "index.yaml"    # each shipped checkpoint's measured level


def checkpoint_index() -> dict:
    """The shipped checkpoints' index (``checkpoints/index.yaml``): ``{"floor": {...}, "checkpoints":
    {name: {role, cell, what, free, best_of_20, source, protocol, learns}}, "protocols": {...}}``,
    ``learns`` derived here: free above the floor of the entry's protocol (the top-level ``floor``,
    the point mass's, unless the entry names one of ``protocols``, e.g. the arm's). ValueError when
    the index and the ``.ckpt`` files disagree (a checkpoint without a level, a level without its
    file, a planner below its floor, an unknown protocol)."""
    import yaml
    index = yaml.safe_load(CHECKPOINT_INDEX.read_text())
    shipped = {p.stem for p in CHECKPOINT_DIR.glob("*.ckpt")}
    listed = set(index["checkpoints"])
    if shipped != listed:
        raise ValueError(f"{CHECKPOINT_INDEX}: lists {sorted(listed - shipped)} without a .ckpt and misses "
                         f"{sorted(shipped - listed)}")
    index.setdefault("protocols", {})
    floors = {"pointmass": float(index["floor"]["free"]),
              **{k: float(v["floor"]["free"]) for k, v in index["protocols"].items()}}
    for name, entry in index["checkpoints"].items():
        entry.setdefault("protocol", "pointmass")
        if entry["protocol"] not in floors:
            raise ValueError(f"{CHECKPOINT_INDEX}: {name} names protocol {entry['protocol']!r}, not one of "
                             f"{sorted(floors)}")
        floor = floors[entry["protocol"]]
        entry["learns"] = float(entry["free"]) > floor
        if entry["role"] == "planner" and not entry["learns"]:
            raise ValueError(f"{CHECKPOINT_INDEX}: {name} is a planner below the floor "
                             f"({entry['free']} <= {floor})")
    return index
