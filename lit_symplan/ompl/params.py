"""The learned planner's settings by name, with string values, as OMPL's ``ParamSet`` holds a
planner's parameters (``setParam("samples", "4")``, ``getParams()``).

The ``ompl`` 2.x wheel does not bind ``ParamSet`` (``Planner.params()`` raises "Unable to convert
function return value"), so a Python planner cannot declare OMPL parameters; ``LearnedPlanner.params()``
returns this object instead, and ``lit_symplan.ompl.harness`` writes its values into the planner's
common properties of the benchmark log, where OMPL's reader and Planner Arena read a planner's
parameters.
"""
from __future__ import annotations

import math

SELECTIONS = ("shortest", "clearance")
NO_FALLBACK = "none"


def _int(name: str, minimum: int):
    def parse(v) -> int:
        try:
            n = int(str(v).strip())
        except ValueError:
            raise ValueError(f"parameter {name} must be an integer >= {minimum}, got {v!r}") from None
        if n < minimum or str(v).strip() not in (str(n), f"+{n}"):
            raise ValueError(f"parameter {name} must be an integer >= {minimum}, got {v!r}")
        return n
    return parse


def _temperature(v) -> float:
    try:
        t = float(str(v).strip())
    except ValueError:
        raise ValueError(f"parameter temperature must be a positive number, got {v!r}") from None
    if not (math.isfinite(t) and t > 0):
        raise ValueError(f"parameter temperature must be a positive number, got {v!r}")
    return t


def _select(v) -> str:
    if str(v) not in SELECTIONS:
        raise ValueError(f"parameter select must be one of {SELECTIONS}, got {v!r}")
    return str(v)


def fallback_planners() -> tuple[str, ...]:
    """The OMPL geometric planners the wheel has, by class name (plus "none")."""
    from ompl import base as ob
    from ompl import geometric as og
    names = [n for n in dir(og) if isinstance(getattr(og, n), type) and issubclass(getattr(og, n),
                                                                                     ob.Planner)]
    return tuple(sorted(names)) + (NO_FALLBACK,)


def _fallback(v) -> str:
    names = fallback_planners()
    if str(v) not in names:
        raise ValueError(f"parameter fallback must name an OMPL geometric planner {names}, got {v!r}")
    return str(v)


PARSERS = {"samples": _int("samples", 1), "steps": _int("steps", 1), "temperature": _temperature,
           "polish": _int("polish", 0), "select": _select, "repair_from": _int("repair_from", 0),
           "fallback": _fallback, "seed": _int("seed", 0)}


class LearnedParams:
    """name -> value of a ``LearnedPlanner``'s settings; ``setParam`` parses and checks the value
    (ValueError, one line) and hands the typed settings to ``on_change``."""

    def __init__(self, values: dict, on_change):
        self._values = {k: PARSERS[k](v) for k, v in values.items()}
        self._on_change = on_change

    def hasParam(self, name: str) -> bool:
        return name in self._values

    def getParamNames(self) -> list[str]:
        return sorted(self._values)

    def _known(self, name: str) -> None:
        if name not in self._values:
            raise ValueError(f"unknown parameter {name!r} (known: {self.getParamNames()})")

    def getParam(self, name: str) -> str:
        self._known(name)
        return _text(self._values[name])

    def setParam(self, name: str, value) -> bool:
        self._known(name)
        new = dict(self._values, **{name: PARSERS[name](value)})
        self._on_change(new)                # may refuse the combination (ValueError)
        self._values = new
        return True

    def getParams(self) -> dict[str, str]:
        return {k: _text(v) for k, v in sorted(self._values.items())}

    def values(self) -> dict:
        return dict(self._values)

    def __repr__(self) -> str:
        return "LearnedParams(" + ", ".join(f"{k}={v}" for k, v in self.getParams().items()) + ")"


def _text(v) -> str:
    return repr(v) if isinstance(v, float) else str(v)
