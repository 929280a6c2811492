"""Which runs a table or figure of the report places, and why it leaves each other run out.

A table is a list of *gates*: each takes a run's record and returns None when the run may be
placed, else the reason in words ("other problems (environments 250-252, ...)", "cell reduced_fa
is not in it"). A run is placed where it passes every gate; otherwise the first gate it fails is
its reason. ``placement_note`` writes that under each table, so a report on a subset or on one
cell says what it did with every run it was given instead of a blanket "no run".
"""
from __future__ import annotations

from ..eval.provenance import variant_words
from ..eval.runs import data_variant_of, on_heldout_problems, run_cell, train_envs_of
from . import paper


def clutter_of(m: dict):
    return (m.get("config") or {}).get("clutter")


def state_space_of(m: dict) -> str:
    """The state space a run planned in (metrics.json's ``state_space``; "r3" when absent)."""
    return str(m.get("state_space") or "r3")


def on_full_protocol(m: dict) -> bool:
    """The paper's protocol exactly (provenance ``full``: its 500 held-out problems, 20 x 8 for a
    learned planner); a run without provenance (render called on hand-made records) by its config."""
    prov = m.get("provenance")
    return bool(prov["protocol"]["full"]) if prov else on_heldout_problems(m)


def at_paper_envs(m: dict) -> bool:
    """Trained on the paper's 60 environments; a classical planner or a floor trains on nothing
    and belongs to every table. A learned run with provenance but no training record (a sampler
    evaluated without a checkpoint) is at no count; a hand-made record without provenance
    (``render`` on plain dicts) is judged by its tag, untagged taken as the paper's setting."""
    n = train_envs_of(m)
    if m.get("provenance") and m["provenance"]["planner"]["kind"] == "learned":
        return n is not None and int(n) == paper.TRAIN_ENVS
    return n in (None, paper.TRAIN_ENVS, str(paper.TRAIN_ENVS))


def what(m: dict) -> str:
    """A run's problems in words: its provenance label, else its environments."""
    from ..eval.provenance import label
    if m.get("provenance"):
        return label(m["provenance"])
    return f"envs {(m.get('config') or {}).get('envs', '?')}"


# -- gates: None = placed, else why not ---------------------------------------------------------

def full_protocol(m):
    return None if on_full_protocol(m) else f"other problems: {what(m)}"


def no_clutter(m):
    return None if clutter_of(m) is None else f"the clutter sweep ({clutter_of(m)} obstacles)"


def point_mass(m):
    s = state_space_of(m)
    return None if s == "r3" else f"state space {s} (the replications table)"


def paper_envs(m):
    return None if at_paper_envs(m) else (f"trained on {train_envs_of(m)} environments (these tables are "
                                          f"at the paper's {paper.TRAIN_ENVS})")


def ordinary_data(m):
    v = data_variant_of(m)
    return None if v is None else (f"trained on the {v} data, {variant_words(v)} (the section beyond "
                                   f"the paper only)")


def clutter_only(m):
    return None if clutter_of(m) is not None else "not a clutter run (evaluate --clutter N)"


def with_train_envs(m):
    return None if train_envs_of(m) is not None else "no training-environment count"


def with_results_file(m):
    from pathlib import Path
    ok = m.get("dir") and (Path(m["dir"]) / "results.npz").is_file()
    return None if ok else "no results.npz beside its metrics.json (the bootstrap needs it)"


def cells(names, what_: str = "it"):
    names = set(names)

    def gate(m):
        return None if run_cell(m) in names else f"cell {run_cell(m)} is not in {what_}"
    return gate


def carries(key: str, words: str):
    def gate(m):
        return None if m.get(key) else f"no {words} in its metrics.json"
    return gate


MAIN = (full_protocol, no_clutter, point_mass, ordinary_data, paper_envs)   # the paper's main setting
HELDOUT = (full_protocol, no_clutter, point_mass, ordinary_data)   # every full-protocol point-mass run


def reason(m: dict, gates) -> str | None:
    """The first gate ``m`` fails, or None when it is placed."""
    for g in gates:
        why = g(m)
        if why:
            return why
    return None


def placed(runs, gates) -> list[dict]:
    return [m for m in runs if reason(m, gates) is None]


def placement_note(runs, gates, extra: dict | None = None) -> str:
    """"Placed: `a`, `b`. Left out: `c` (why); ..." for the runs given; ``extra``: {dir: reason} for
    runs a table left out beyond its gates (a cell at one environment count in a curve, say)."""
    extra = extra or {}
    into, out = [], {}
    for m in runs:
        d = m.get("dir", "?")
        why = reason(m, gates) or extra.get(d)
        if why:
            out.setdefault(why, []).append(f"`{d}`")
        else:
            into.append(f"`{d}`")
    parts = ["Placed: " + (", ".join(into) if into else "none of the runs given") + "."]
    if out:
        parts.append("Left out: " + "; ".join(f"{', '.join(ds)} ({why})" for why, ds in out.items()) + ".")
    return "*" + " ".join(parts) + "*"
