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


def check_class_paths(config: Any, origin: str = "config", allowed: Iterable[str] | None = None) -> None:
    """Raise ValueError if any ``class_path`` in a nested config (dicts, lists, jsonargparse
    Namespaces) does not name a class defined under ``allowed`` (default ``allowed_prefixes()``)."""
    allowed = allowed_prefixes() if allowed is None else tuple(allowed)

    def walk(node, where):
        if hasattr(node, "as_dict") and callable(node.as_dict):     # a jsonargparse Namespace
            node = node.as_dict()
        if isinstance(node, dict):
            if "class_path" in node:
                why = refusal(node["class_path"], origin, where, allowed)
                if why:
                    raise ValueError(why)
            for k, v in node.items():
                walk(v, f"{where}.{k}" if where else str(k))
        elif isinstance(node, (list, tuple)):
            for i, v in enumerate(node):
                walk(v, f"{where}[{i}]")

    walk(config, "")


def import_class(class_path: str, origin: str = "config", where: str = "class_path",
                 allowed: Iterable[str] | None = None) -> type:
    """The class ``class_path`` names, after the allow-list check (ValueError when refused)."""
    allowed = allowed_prefixes() if allowed is None else tuple(allowed)
    obj, _ = _resolve(class_path, allowed)
    if obj is None:
        raise ValueError(refusal(class_path, origin, where, allowed))
    return obj


def check_fit_config(config: Any, origin: str = "config") -> None:
    """check_class_paths on a whole fit config (a cell, scale or recipe file): its ``trainer``
    section may also name Lightning's loggers and callbacks, every other section only our classes."""
    if hasattr(config, "as_dict") and callable(config.as_dict):
        config = config.as_dict()
    if not isinstance(config, dict):
        return
    for key, node in config.items():
        extra = TRAINER_CLASS_PREFIXES if key == "trainer" else ()
        check_class_paths({key: node}, origin, allowed_prefixes(extra))


def check_yaml_file(path, origin: str | None = None) -> None:
    """check_fit_config on a YAML file, read with ``yaml.safe_load`` (so nothing in it runs); a
    file that does not parse is left to its reader's own error."""
    import yaml
    try:
        with open(path) as f:
            config = yaml.safe_load(f)
    except (OSError, yaml.YAMLError):
        return
    check_fit_config(config, origin or f"config {path}")


def check_argument_value(key: str, value: str, origin: str = "command line") -> None:
    """A command-line value that names a class (``--trainer.logger=pkg.mod.Class``, or a YAML/JSON
    mapping with a class_path) is held to the allow-list of its section, before jsonargparse
    imports it. A dotted value is a class path only if its first name is an importable top-level
    module (``importlib.util.find_spec`` of a top-level name runs none of its code)."""
    import importlib.util

    import yaml
    section = key.lstrip("-").split(".", 1)[0]
    allowed = allowed_prefixes(TRAINER_CLASS_PREFIXES if section == "trainer" else ())
    value = value.strip()
    if value.startswith(("{", "[")):
        try:
            parsed = yaml.safe_load(value)
        except yaml.YAMLError:
            return
        check_class_paths(parsed, origin, allowed)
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
