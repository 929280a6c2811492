"""Plain-text / markdown tables of metrics with the paper's number beside ours.

``floors_table(metrics_list)`` follows Table floors: free %, best-of-K %, clearance (learned rows
over all samples, classical rows over solved ones), s/query and the device, each learned number
followed by the floors measured on the same problems (the space's trivial floor, the point
mass's straight line or the rigid body's geodesic, and the best untrained prior).
"""
from __future__ import annotations

from .paper import FLOORS, PRIOR_BEST_OF_20, REPLICATIONS
from .provenance import HELDOUT_QUERIES as HQ  # 500: the protocol's problems
from .runs import on_heldout_problems


def _f(x, fmt="{:.2f}") -> str:
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    return fmt.format(x)


def markdown(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def paper_key(m: dict) -> str:
    """Which paper row a metrics.json belongs to: its cell if set, else its planner name."""
    return str(m.get("cell") or m.get("planner_name") or "")


def full_protocol(m: dict) -> bool:
    """Whether a run is the paper's full protocol, so its figure may stand beside ours: from the
    provenance when there is one; otherwise only what the file shows it to be (500 held-out
    problems at the training density and, for a learned planner, 20 samples x 8 steps), never
    assumed from what it does not say (a bare ``summarize`` of a few queries is not full)."""
    from .provenance import is_full
    prov = m.get("provenance")
    if prov:
        return bool(prov["protocol"]["full"])
    cfg = m.get("config") or {}
    problems = "heldout" if cfg.get("clutter") is None and on_heldout_problems(m) else "other"
    return is_full(problems, m.get("queries"), m.get("environments"), m.get("kind", "learned"),
                   m.get("samples_per_query"), cfg.get("steps"))


def floors_rows(metrics_list: list[dict], with_floors: bool = True) -> tuple[list[str], list[list[str]]]:
    header = ["planner", "free %", "paper", "best-of-K %", "clearance", "paper",
              "s/query (wall, as recorded)", "paper", "device"]
    rows = []
    for m in metrics_list:
        clutter = (m.get("config") or {}).get("clutter")
        heldout = on_heldout_problems(m)
        prov = m.get("provenance")
        point_mass = m.get("state_space", "r3") == "r3"
        full = full_protocol(m)      # the paper's numbers are for its full protocol only
        p = FLOORS.get(paper_key(m), {}) if full and point_mass else {}
        K = m.get("samples_per_query", "")
        if prov:
            from .provenance import label
            where = "" if full else f"; {label(prov)}"
        else:
            where = (("" if clutter is None else f", {clutter} obstacles")
                     + ("" if heldout else ", NOT held-out")
                     + ("" if full or clutter is not None or not heldout
                        else f"; subset, {m.get('queries', '?')} queries"))
        # the hybrid runs as a classical planner (one plan per query) but is not one
        kind = "hybrid" if str(m.get("planner_name", "")).startswith("hybrid") else m.get("kind", "?")
        rows.append([f"{m.get('cell') or m.get('planner_name', '?')} ({kind}{where})",
                     _f(m.get("free")), _f(p.get("free")), f"{_f(m.get('best_of_k'))} (K={K})",
                     f"{_f(m.get('clearance'), '{:+.3f}')} ({m.get('clearance_over', '?')})",
                     _f(p.get("clearance"), "{:+.3f}"), _f(m.get("seconds_per_query"), "{:.4f}"),
                     _f(p.get("seconds"), "{:.3f}"), m.get("device", "")])
    if with_floors:
        rows += floor_rows(metrics_list)
    return header, rows


def floor_rows(metrics_list: list[dict]) -> list[list[str]]:
    """The floors measured on the same problems as each run (straight line, best untrained prior),
    once per distinct set, with the paper's floor beside them on its own problems only."""
    rows, seen = [], set()
    for m in metrics_list:
        fl = m.get("floors")
        if not fl:
            continue
        name = next(k for k in fl if k != "prior")            # the space's floor_name
        key = (name, round(fl[name]["free"], 6), round(fl["prior"]["best_of_k"], 6))
        if key in seen:
            continue
        seen.add(key)
        prov = m.get("provenance")
        # the paper's floors are over its 500 held-out problems, not over a subset of them
        paper40 = (prov["protocol"]["problems"] == "heldout" and prov["protocol"]["queries"] == HQ
                   if prov else (m.get("config") or {}).get("clutter") is None and on_heldout_problems(m)
                   and m.get("queries") == HQ)
        point_mass = m.get("state_space", "r3") == "r3"
        paper_floor = FLOORS["straight"]["free"] if point_mass else REPLICATIONS["rigid"]["floor"]
        rows.append([f"floor: {'straight line' if name == 'straight' else name}", _f(fl[name]["free"]),
                     _f(paper_floor) if paper40 else "-",
                     _f(fl[name]["best_of_k"]) + " (K=1)", "", "", "", "", "same problems"])
        pr = fl["prior"]
        paper_prior = f"; paper {PRIOR_BEST_OF_20})" if paper40 and point_mass else ")"
        rows.append([f"floor: best untrained prior (std={pr['std']:g})", _f(pr["free"]), "-",
                     f"{_f(pr['best_of_k'])} (K={pr.get('samples', '?')}" + paper_prior,
                     "", "", "", "", "same problems"])
    return rows


def floors_table(metrics_list: list[dict], with_floors: bool = True) -> str:
    return markdown(*floors_rows(metrics_list, with_floors))
