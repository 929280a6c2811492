"""Plain-text / markdown tables of metrics with the paper's number beside ours.

``floors_table(metrics_list)`` follows Table floors: free %, best-of-K %, clearance (learned rows
over all samples, classical rows over solved ones), s/query and the device, each learned number
followed by the floors measured on the same problems (the space's trivial floor, the point
mass's straight line or the rigid body's geodesic, and the best untrained prior).
"""
from __future__ import annotations

from ..eval.curves import Curves
from ..eval.provenance import HELDOUT_QUERIES as HQ  # 500: the protocol's problems
from ..eval.runs import on_heldout_problems
from .paper import FLOORS, PRIOR_BEST_OF_20, REPLICATIONS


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
    from ..eval.provenance import is_full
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
            from ..eval.provenance import label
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


def curves_table(c: Curves) -> str:
    """Markdown: each run's best-of-N at a few N, free rate per NFE and the seconds, with bands."""
    if not c.best_of_n:
        return ("No run of the paper's setting (held-out problems, 40 obstacles, 60 training "
                "environments or untagged) with a results.npz: no compute-matched curves.")

    def cell(y, lo, hi):
        return f"{y:.1f} [{lo:.1f}, {hi:.1f}]"
    rows = []
    for cb, cn, cs in zip(c.best_of_n, c.nfe, c.seconds):
        K = len(cb.x)
        ns = [n for n in (1, 5, 10, 20) if n <= K] or [K]
        bon = ", ".join(f"N={n}: {cell(cb.y[n - 1], cb.lo[n - 1], cb.hi[n - 1])}" for n in ns)
        if cb.kind == "learned":
            nfe = ", ".join(f"{int(x)}: {cell(y, lo, hi)}" for x, y, lo, hi in zip(cn.x, cn.y, cn.lo, cn.hi))
            sec = ", ".join(f"{s:.4f} s: {y:.1f}" for s, y in zip(cs.x, cs.y))
        else:
            nfe = "- (no network)"
            sec = f"{cs.x[0]:.4f} s: {cs.y[0]:.1f}"
        rows.append([cb.label, cb.kind, bon, nfe, sec])
    note = (f"Bands: 95% percentile intervals of {c.n_boot} bootstrap resamples of the {c.environments} "
            "environments, one resample set shared by every point (paired). Best-of-N is exact from the "
            "K samples; seconds per query of a learned point include the dense check of its K samples.")
    if c.skipped:
        note += "\n\nLeft out of the curves: " + "; ".join(f"`{d}` ({why})" for d, why in c.skipped)
    return markdown(["run", "kind", "success % at N samples", "free % at NFE per sample",
                     "success % at seconds per query"], rows) + "\n\n" + note
