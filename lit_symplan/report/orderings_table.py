"""The paper's orderings as a markdown table: each claim of ``eval.orderings.CLAIMS`` measured
per seed, its verdict, qualified where the claim's models are below the floor."""
from __future__ import annotations

from ..eval.bootstrap import N_BOOT
from ..eval.orderings import CLAIMS, Claim, evaluate_claim


def below_floor(claim: Claim, by_cell: dict, floor: float | None) -> dict:
    """{cell: mean free %} of the claim's trained cells at or below ``floor`` (the straight line on
    the same problems); {} when the claim is about the floor itself or no floor is known."""
    from ..eval.runs import cell_stat
    cells = claim.plus + claim.minus
    if floor is None or "straight" in cells:
        return {}
    rates = {c: cell_stat(by_cell.get(c, []))["mean"] for c in dict.fromkeys(cells) if by_cell.get(c)}
    return {c: r for c, r in rates.items() if r <= floor}


def qualified(verdict_: str, low: dict, cells: tuple, floor: float | None) -> str:
    """The verdict, said with the cells below the floor: when every model of the claim is below it
    the claim is not tested (models that do not beat the straight line say nothing of symmetry)."""
    if not low:
        return verdict_
    which = ", ".join(f"{c} {r:.2f}" for c, r in low.items())
    if len(low) == len(set(cells)):
        return (f"not tested: every model is below the floor ({which}; straight line {floor:.2f}); "
                f"read {verdict_}")
    return f"{verdict_}, with {which} below the floor (straight line {floor:.2f})"


def seed_columns(t: dict) -> tuple[str, str]:
    """("seed 0: +1.00 [+0.50, +1.50]; seed 1: ...", "**+1.00 +/- 0.10** (n=2)") of an
    ``evaluate_claim`` result; a seed paired with a baseline of another seed names it."""
    def one(r):
        ci = f"{r['diff']:+.2f} [{r['ci95'][0]:+.2f}, {r['ci95'][1]:+.2f}]"
        if r["seed"] is None:
            return ci
        other = ", ".join(f"{c} seed {s}" for c, s in (r.get("reused") or {}).items())
        return f"seed {r['seed']}" + (f" (against {other})" if other else "") + f": {ci}"
    a = t["across"]
    mean = f"**{a['mean']:+.2f} +/- {a['se']:.2f}** (n={a['n']})" if a["n"] > 1 else f"**{a['mean']:+.2f}**"
    return "; ".join(one(r) for r in t["per_seed"]), mean


def orderings_table(runs: list[dict], load, n_boot: int = N_BOOT, floor: float | None = None) -> str:
    """Every claim of CLAIMS as a markdown row: ours per seed with its interval, seed-matched mean
    +/- SE, the paper's figure and the verdict ("not run" where a cell has no run), qualified where
    the claim's models are below ``floor`` (``qualified``)."""
    from ..eval.runs import group
    from .table import markdown
    by_cell = group(runs)
    rows = []
    for c in CLAIMS:
        t = evaluate_claim(c, by_cell, load, n_boot)
        if t is None:
            rows.append([c.text, f"`{c.contrast}`", "not run", "", c.paper, ""])
            continue
        seeds, mean = seed_columns(t)
        v = qualified(t["verdict"], below_floor(c, by_cell, floor), c.plus + c.minus, floor)
        rows.append([c.text, f"`{c.contrast}`", seeds, mean, c.paper, v])
    rule = ("Each seed: the paired bootstrap over environments (95% interval); the verdict is 'yes' when "
            "the claim's rule holds on every seed's interval, 'no' when every seed contradicts it, else "
            "'undecided' (lit_symplan/eval/orderings.py); a claim whose models are all below the floor "
            "(the straight line on the same problems) is not tested, whatever its interval says.")
    return markdown(["the paper's claim", "contrast", "ours, per seed [95% CI]", "seed-matched",
                     "paper", "reproduces?"], rows) + "\n\n" + rule
