"""The paper's orderings, tested: each claim is a contrast between cells (A - B, or the
interaction of the two-by-two), measured per seed with the paired bootstrap over environments
on the same problems, matched across seeds, and judged by a rule that can fail.

A contrast is ``sum(rate of plus cells) - sum(rate of minus cells)``; one bootstrap replicate
draws the environments once and recomputes every cell's rate on that draw (each cell with its
own samples per query, so a classical planner's one run and a learned planner's 20 samples pair
correctly). Seeds are matched by the training seed of the provenance; a cell without training (the
straight line) pairs with every seed.

Rules, on each seed's 95% interval [lo, hi]:

    positive     holds if lo > 0           contradicted if hi < 0
    negative     holds if hi < 0           contradicted if lo > 0
    not_above    holds if lo <= 0          contradicted if lo > 0      (A does not beat B)
    not_below    holds if hi >= 0          contradicted if hi < 0      (A does not fall short of B)
    small(x)     holds if -x <= lo, hi <= x   contradicted if hi < -x or lo > x
    at_most(x)   holds if hi <= x          contradicted if lo > x

The verdict is "yes" when the rule holds on every seed, "no" when it is contradicted on every
seed, else "undecided" (the intervals straddle the rule's edge, or the seeds disagree). A contrast
measured without a rule (``none``) has its intervals and no verdict.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bootstrap import N_BOOT, across_seeds, bootstrap_rates, same_problems
from .metrics import per_env_counts


@dataclass(frozen=True)
class Claim:
    text: str                 # the paper's claim, in words
    plus: tuple[str, ...]     # cells whose rates are added
    minus: tuple[str, ...]    # cells whose rates are subtracted
    paper: str                # the paper's figure for the contrast
    rule: str                 # positive | negative | not_above | not_below | small | at_most | none
    bound: float = 0.0        # x of small(x) / at_most(x)

    @property
    def contrast(self) -> str:
        if len(self.plus) == 2:       # the interaction of a two-by-two
            return f"({self.plus[0]} - {self.minus[0]}) - ({self.minus[1]} - {self.plus[1]})"
        return f"{self.plus[0]} - {self.minus[0]}"


CLAIMS = (
    Claim("the world model does not beat the straight line", ("world",), ("straight",),
          "-1.02 [-3.06, +0.90]", "not_above"),
    Claim("the frame beats the world frame by a large margin", ("reduced",), ("world",), "+36.5", "positive"),
    Claim("query conditioning alone is worth about a point", ("query_conditioned",), ("world",),
          "+1.01", "small", 2.0),
    Claim("translation is part of the frame's gain", ("translation",), ("world",), "+12.3 of +30.1",
          "positive"),
    Claim("SE(3) augmentation barely moves the world model", ("world_se3_aug",), ("world",),
          "at most +2.1", "at_most", 2.1),
    Claim("roll augmentation is worth under a point", ("reduced_roll_aug",), ("reduced",), "+0.8",
          "small", 1.0),
    Claim("frame averaging is worth under a point", ("reduced_fa",), ("reduced",), "+0.68", "small", 1.0),
    Claim("the SO(2) backbone is worth little at convergence", ("reduced_so2",), ("reduced",),
          "+0.15 (converged)", "small", 1.0),
    Claim("local geometry is a large effect in the world frame", ("world_local",), ("world",), "+40.0",
          "positive"),
    Claim("with local geometry the frame still adds", ("reduced_local",), ("world_local",), "+24.8",
          "positive"),
    Claim("frame and local geometry are sub-additive", ("reduced_local", "world"), ("world_local", "reduced"),
          "-11.7", "negative"),
    Claim("DDPM shows the frame's gap", ("reduced_ddpm",), ("world_ddpm",), "+37.0 (300 epochs)", "positive"),
)


def judge(rule: str, lo: float, hi: float, bound: float = 0.0) -> str:
    """'holds', 'contradicted' or 'undecided' for one interval (see the module doc)."""
    x = bound
    if rule == "positive":
        return "holds" if lo > 0 else "contradicted" if hi < 0 else "undecided"
    if rule == "negative":
        return "holds" if hi < 0 else "contradicted" if lo > 0 else "undecided"
    if rule == "not_above":
        return "holds" if lo <= 0 else "contradicted"
    if rule == "not_below":
        return "holds" if hi >= 0 else "contradicted"
    if rule == "small":
        return "holds" if -x <= lo and hi <= x else "contradicted" if hi < -x or lo > x else "undecided"
    if rule == "at_most":
        return "holds" if hi <= x else "contradicted" if lo > x else "undecided"
    if rule == "none":
        return "unjudged"
    raise ValueError(f"unknown rule {rule!r} (positive, negative, not_above, not_below, small, at_most, "
                     f"none)")


def verdict(judgements: list[str]) -> str:
    if judgements and all(j == "holds" for j in judgements):
        return "yes"
    if judgements and all(j == "contradicted" for j in judgements):
        return "no"
    return "undecided"


def contrast_bootstrap(plus: list, minus: list, n_boot: int = N_BOOT, seed: int = 0) -> dict:
    """Observed contrast and its paired-bootstrap interval over environments for results mappings
    on the same problems (ValueError naming the mismatch otherwise)."""
    every = list(plus) + list(minus)
    for d in every[1:]:
        same_problems(every[0], d)
    counts = [per_env_counts(d)[1:] for d in every]
    E = counts[0][0].size
    idx = np.random.default_rng(seed).integers(0, E, size=(n_boot, E))
    signs = [1.0] * len(plus) + [-1.0] * len(minus)
    boot = sum(s * bootstrap_rates(num, den, idx=idx) for s, (num, den) in zip(signs, counts))
    obs = sum(s * 100.0 * num.sum() / den.sum() for s, (num, den) in zip(signs, counts))
    lo, hi = np.percentile(boot, [2.5, 97.5])
    return {"diff": float(obs), "ci95": [float(lo), float(hi)], "se": float(boot.std(ddof=1)),
            "environments": int(E), "n_boot": int(n_boot)}


def run_seed(m: dict):
    """The training seed of a run (None for a planner that was not trained)."""
    tr = (m.get("provenance") or {}).get("training") or {}
    return tr.get("seed")


def evaluate_claim(claim: Claim, by_cell: dict, load, n_boot: int = N_BOOT,
                   reuse_single: bool = False) -> dict | None:
    """One claim over the runs ``by_cell`` (cell -> list of run dicts); ``load(run)`` gives its
    results mapping. None when a cell of the claim has no run, or no seed is common to its cells.
    ``reuse_single``: a trained cell with one run pairs with every seed of the others (a new model's
    seeds against one baseline), named in that seed's ``reused`` ({cell: the run's own seed})."""
    cells = claim.plus + claim.minus
    if any(not by_cell.get(c) for c in cells):
        return None
    seeded = [c for c in cells if run_seed(by_cell[c][0]) is not None]
    single = {c for c in seeded if reuse_single and len(by_cell[c]) == 1}
    own = [{run_seed(m) for m in by_cell[c]} for c in seeded if c not in single]
    # one run in every cell: one pairing, under the seed of the first (the plus side's model)
    seeds = (sorted(set.intersection(*own)) if own else
             [run_seed(by_cell[next(c for c in cells if c in single)][0])] if single else [None])
    if not seeds:
        return None
    per_seed = []
    for s in seeds:
        pick = {c: next(m for m in by_cell[c] if c not in seeded or c in single or run_seed(m) == s)
                for c in cells}
        r = contrast_bootstrap([load(pick[c]) for c in claim.plus], [load(pick[c]) for c in claim.minus],
                               n_boot=n_boot)
        r["seed"] = s
        r["runs"] = {c: pick[c].get("dir") for c in cells}
        r["reused"] = {c: run_seed(pick[c]) for c in sorted(single) if run_seed(pick[c]) != s}
        r["judgement"] = judge(claim.rule, *r["ci95"], claim.bound)
        per_seed.append(r)
    return {"claim": claim, "per_seed": per_seed, "across": across_seeds([r["diff"] for r in per_seed]),
            "verdict": verdict([r["judgement"] for r in per_seed])}
