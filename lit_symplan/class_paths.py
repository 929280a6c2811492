"""Which classes a YAML file (or a checkpoint) may name: the one allow-list of the package.

Every ``class_path`` the package reads from outside (cell, scale, data, grid and recipe YAML, a
checkpoint's hyper-parameters, a fit command line) must name a class *defined* under an allowed
prefix, and is checked before anything it names is imported or called:

* ``lit_symplan.`` always;
* for a fit's trainer parts only, Lightning's loggers and callbacks (``TRAINER_CLASS_PREFIXES``);
* whatever the user adds explicitly in the environment variable ``LIT_SYMPLAN_TRUSTED_CLASSES``
  (comma-separated module prefixes, e.g. ``mylab.planners,mylab.nets``): code the user chose
  to run, named where they run it, never by the file being read.

A path is resolved by importing only modules whose names lie under an allowed prefix (the longest
such module of the path), then following attributes; the object reached must be a class whose own
``__module__`` is allowed, so ``lit_symplan.<module>.<something that module imported>`` is refused
too, not just a foreign prefix.
"""
from __future__ import annotations

import importlib
import os
import re
from pathlib import Path
from typing import Any, Iterable

TRUST_ENV = "LIT_SYMPLAN_TRUSTED_CLASSES"
PACKAGE_PREFIXES: tuple[str, ...] = ("lit_symplan.",)
TRAINER_CLASS_PREFIXES: tuple[str, ...] = ("lightning.pytorch.loggers.", "lightning.pytorch.callbacks.")
DOTTED = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)+$")


def user_prefixes() -> tuple[str, ...]:
    """The prefixes the user trusts explicitly (``LIT_SYMPLAN_TRUSTED_CLASSES``), each ending in '.'."""
    raw = os.environ.get(TRUST_ENV, "")
    out = []
    for part in raw.split(","):
        part = part.strip().rstrip(".")
        if not part:
            continue
        if not DOTTED.match(part) and not part.isidentifier():
            raise ValueError(f"{TRUST_ENV}: {part!r} is not a module name such as mylab.planners")
        out.append(part + ".")
    return tuple(out)


def allowed_prefixes(extra: Iterable[str] = ()) -> tuple[str, ...]:
    """lit_symplan, then ``extra`` (e.g. TRAINER_CLASS_PREFIXES), then the user's prefixes."""
    return tuple(dict.fromkeys((*PACKAGE_PREFIXES, *extra, *user_prefixes())))


def _under(name: str, allowed: tuple[str, ...]) -> bool:
    return (name + ".").startswith(allowed)


def _resolve(class_path: Any, allowed: tuple[str, ...]) -> tuple[Any, str]:
    """(the class, '') when ``class_path`` names a class defined under ``allowed``, else (None,
    what it names instead); nothing outside ``allowed`` is imported to find out."""
    if not isinstance(class_path, str) or not _under(class_path, allowed):
        return None, "a path outside them"
    parts = class_path.split(".")
    for i in range(len(parts) - 1, 0, -1):
        name = ".".join(parts[:i])
        if not _under(name, allowed):
            break
        try:
            obj = importlib.import_module(name)
        except ImportError:
            continue
        for attr in parts[i:]:
            obj = getattr(obj, attr, None)
            if obj is None:
                return None, "nothing (no such attribute)"
        if not isinstance(obj, type):
            return None, f"a {type(obj).__name__}, not a class"
        if not _under(obj.__module__, allowed):
            return None, f"{obj.__module__}.{obj.__qualname__}"
        return obj, ""
    return None, "nothing (no such module)"


def outside(class_path: Any, allowed: tuple[str, ...]) -> str:
    """'' when ``class_path`` names a class defined under ``allowed``, else what it names instead."""
    return _resolve(class_path, allowed)[1]


def refusal(class_path: Any, origin: str, where: str, allowed: tuple[str, ...]) -> str:
    """The one-line reason ``class_path`` is refused, or '' when it is allowed."""
    bad = outside(class_path, allowed)
    if not bad:
        return ""
    return (f"{origin}: class_path {class_path!r} at {where or '<root>'} is not allowed: it names {bad} "
            f"(only classes defined under {', '.join(allowed)}; trust more with {TRUST_ENV})")


MAX_CONFIG_BYTES = 1 << 20      # a larger file named in a config is no config jsonargparse would load


def referenced_file(value: Any, base=None) -> Path | None:
    """The file a config string names, as jsonargparse would load it in place of a value (a
    ``--data d.yaml`` on the command line, ``data: d.yaml`` inside a config file): relative to
    ``base`` (the naming file's folder) or the working directory; None when it names no file."""
    if not isinstance(value, str) or not value or "\n" in value or len(value) > 4096:
        return None
    for folder in ([Path(base)] if base is not None else []) + [Path.cwd()]:
        try:
            path = folder / value
            if path.is_file():
                return path
        except (OSError, ValueError):
            pass
    return None


def load_referenced(path: Path) -> Any:
    """A file a config names, read with ``yaml.safe_load`` (so nothing in it runs); None when it
    is too large or does not parse (then it is no config, and its reader says so)."""
    import yaml
    try:
        if path.stat().st_size > MAX_CONFIG_BYTES:
            return None
        with open(path) as f:
            return yaml.safe_load(f)
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return None


def check_class_paths(config: Any, origin: str = "config", allowed: Iterable[str] | None = None,
                      base=None, follow_files: bool = False) -> None:
    """Raise ValueError if any ``class_path`` in a nested config (dicts, lists, jsonargparse
    Namespaces) does not name a class defined under ``allowed`` (default ``allowed_prefixes()``).

    With ``follow_files`` (a fit config, which jsonargparse reads), a string that names a file
    (relative to ``base`` or the working directory) is read and checked the same way: jsonargparse
    loads such a file in place of the value, so a config could otherwise hide a class in it."""
    allowed = allowed_prefixes() if allowed is None else tuple(allowed)
    seen: set[str] = set()

    def walk(node, where, folder):
        if hasattr(node, "as_dict") and callable(node.as_dict):     # a jsonargparse Namespace
            node = node.as_dict()
        if isinstance(node, dict):
            if "class_path" in node:
                why = refusal(node["class_path"], origin, where, allowed)
                if why:
                    raise ValueError(why)
            for k, v in node.items():
                walk(v, f"{where}.{k}" if where else str(k), folder)
        elif isinstance(node, (list, tuple)):
            for i, v in enumerate(node):
                walk(v, f"{where}[{i}]", folder)
        elif follow_files and (path := referenced_file(node, folder)) is not None:
            real = os.path.realpath(path)
            if real not in seen:
                seen.add(real)
                walk(load_referenced(path), f"{where} (file {node})", path.parent)

    walk(config, "", base)


def import_class(class_path: str, origin: str = "config", where: str = "class_path",
                 allowed: Iterable[str] | None = None) -> type:
    """The class ``class_path`` names, after the allow-list check (ValueError when refused)."""
    allowed = allowed_prefixes() if allowed is None else tuple(allowed)
    obj, _ = _resolve(class_path, allowed)
    if obj is None:
        raise ValueError(refusal(class_path, origin, where, allowed))
    return obj


def check_fit_config(config: Any, origin: str = "config", base=None) -> None:
    """check_class_paths on a whole fit config (a cell, scale or recipe file, whose folder is
    ``base``): its ``trainer`` section may also name Lightning's loggers and callbacks, every other
    section only our classes; a file a section names (``data: d.yaml``) is checked as that section."""
    if hasattr(config, "as_dict") and callable(config.as_dict):
        config = config.as_dict()
    if not isinstance(config, dict):
        return
    for key, node in config.items():
        extra = TRAINER_CLASS_PREFIXES if key == "trainer" else ()
        check_class_paths({key: node}, origin, allowed_prefixes(extra), base=base, follow_files=True)


def check_yaml_file(path, origin: str | None = None) -> None:
    """check_fit_config on a YAML file, read with ``yaml.safe_load`` (so nothing in it runs); a
    file that does not parse is left to its reader's own error."""
    import yaml
    try:
        with open(path) as f:
            config = yaml.safe_load(f)
    except (OSError, yaml.YAMLError):
        return
    check_fit_config(config, origin or f"config {path}", base=Path(path).parent)


def check_argument_value(key: str, value: str, origin: str = "command line") -> None:
    """A command-line value that names a class (``--trainer.logger=pkg.mod.Class``, or a YAML/JSON
    mapping with a class_path) is held to the allow-list of its section, before jsonargparse
    imports it. A dotted value is a class path only if its first name is an importable top-level
    module (``importlib.util.find_spec`` of a top-level name runs none of its code). A value that
    parses as a YAML mapping or list (``class_path: pkg.Class``, braces or not), or names a file
    (``--data d.yaml``, which jsonargparse loads in its place), is checked as the config it is."""
    import importlib.util

    import yaml
    section = key.lstrip("-").split(".", 1)[0]
    allowed = allowed_prefixes(TRAINER_CLASS_PREFIXES if section == "trainer" else ())
    value = value.strip()
    name = key.lstrip("-").rstrip("+")
    if referenced_file(value) is not None:
        check_class_paths({name: value}, origin, allowed, follow_files=True)
        return
    try:
        parsed = yaml.safe_load(value)
    except yaml.YAMLError:
        parsed = None
    if isinstance(parsed, (dict, list)):
        check_class_paths({name: parsed}, origin, allowed, follow_files=True)
        return
    if not DOTTED.match(value) or _under(value, allowed):
        if DOTTED.match(value):
            why = refusal(value, origin, key, allowed)
            if why:
                raise ValueError(why)
        return
    try:
        importable = importlib.util.find_spec(value.split(".", 1)[0]) is not None
    except (ImportError, ValueError):
        importable = False
    if importable:
        raise ValueError(refusal(value, origin, key, allowed))
