"""The report's section beyond the paper: the experiment it would run next (``eval.questions``).

Each question's contrasts are measured as the orderings are (``orderings.evaluate_claim``: per seed,
the paired bootstrap over environments), on the full-protocol point-mass runs of its training data
(few-directions runs answer only their own question, and the ordinary ones never take them) at the
paper's 60 environments, or at every training-environment count given (one row per count). A
trained cell with one run is paired with every seed of the others, and the row names it. A
contrast whose cells did not all run reads "not run", naming the missing cells. A data-variant
question's ``cell@ordinary`` takes that cell's ordinary-data runs at the paper's 60 environments.
"""
from __future__ import annotations

from ..eval.bootstrap import N_BOOT
from ..eval.orderings import evaluate_claim, run_seed
from ..eval.provenance import LEGACY_DATA_DIRS, variant_words
from ..eval.questions import ORDINARY, QUESTIONS
from ..eval.runs import data_variant_of, group, run_cell, train_envs_of
from . import paper
from . import placement as pl
from .orderings_table import below_floor, qualified, seed_columns
from .table import markdown

RULE_WORDS = {"positive": "> 0", "negative": "< 0", "not_above": "not above 0", "not_below": "not below 0",
              "small": "within +/-{b:g}", "at_most": "at most {b:g}"}


def _in_a_question(m):
    """None when some question takes the run (its cell, its training data, its environment count)."""
    v, cell = data_variant_of(m), run_cell(m)
    if not any(v == d for q in QUESTIONS for _, d in q.asks()):
        return f"trained on the {v} data, which no question asks about"
    mine = [q for q in QUESTIONS if (cell, v) in q.asks()]
    if not mine:
        return f"cell {cell} is in no question" + ("" if v is None else f" on the {v} data")
    if pl.at_paper_envs(m) or any(q.per_train_envs and train_envs_of(m) is not None for q in mine):
        return None
    return f"trained on {train_envs_of(m)} environments (only the last question takes other counts)"


GATES = (pl.full_protocol, pl.no_clutter, pl.point_mass, pl.with_results_file, _in_a_question)


def runs_of(runs, data, n=None) -> list[dict]:
    """The placed runs of training data ``data`` (None: the ordinary data) at ``n`` training
    environments, or at the paper's 60."""
    at = (lambda m: train_envs_of(m) is not None and int(train_envs_of(m)) == n) if n is not None \
        else pl.at_paper_envs
    return [m for m in pl.placed(runs, GATES) if data_variant_of(m) == data and at(m)]


def question_runs(runs, q, n=None) -> list[dict]:
    """The placed runs question ``q`` measures on its own training data (see ``runs_of``)."""
    return runs_of(runs, q.data, n)


def _by_cell(runs, q, mine) -> dict:
    """cell -> runs for question ``q``'s contrasts: its own data's runs ``mine``, and for each
    ``cell@ordinary`` it names, that cell's ordinary-data runs at the paper's 60 environments."""
    by_cell = group(mine)
    wanted = {c for c in q.cells if c.endswith(ORDINARY)}
    if wanted:
        ordinary = group(runs_of(runs, None))
        by_cell.update({c + ORDINARY: ms for c, ms in ordinary.items() if c + ORDINARY in wanted})
    return by_cell


def _steps(q, mine) -> str:
    """', 7,496 steps' (the optimiser steps of the question's runs at one count, from the
    checkpoints), or each cell's where they differ: a count's contrast is read at matched steps."""
    by = {c: sorted({((m.get("provenance") or {}).get("training") or {}).get("steps") for m in ms} - {None})
          for c, ms in group(mine).items() if c in q.cells}
    every = {s for v in by.values() for s in v}
    if len(every) == 1:
        return f", {every.pop():,} optimiser steps"
    return "".join(f", {c} {'/'.join(f'{s:,}' for s in v)} steps" for c, v in by.items() if v)


def _paper_at(claim, n) -> str:
    """The paper's figure for a per-count contrast at our count ``n`` (its own count, or the one
    ``paper.PAPER_ENVS_BESIDE`` puts it beside), all the paper's counts where ``n`` is None, else
    the claim's own. The paper's budget is matched epochs; ours, the contrast's steps."""
    by = paper.LOCAL_GAP_BY_ENVS.get(claim.contrast)
    if not by:
        return claim.paper
    budget = f"{paper.LOCAL_GAP_SEEDS} seeds, matched {paper.LOCAL_GAP_EPOCHS} epochs"
    if n is None:
        return ", ".join(f"{d:+.2f} ± {e:.2f} at {k}" for k, (d, e) in by.items()) + f" ({budget} each)"
    k = n if n in by else paper.PAPER_ENVS_BESIDE.get(n)
    if k not in by:
        return f"- (the paper gives {', '.join(map(str, by))} environments)"
    d, e = by[k]
    return f"{d:+.2f} ± {e:.2f} ({budget}" + (")" if k == n else f"; the paper's {k} environments)")


def _runs_used(t, by_cell) -> str:
    """'world_equivariant seeds 0, 1; world seed 0' (a cell given one seed twice never gets here:
    ``report.check_one_configuration_per_cell`` refuses it)."""
    by_dir = {m.get("dir"): m for ms in by_cell.values() for m in ms}
    seeds: dict = {}
    for r in t["per_seed"]:
        for c, d in r["runs"].items():
            seeds.setdefault(c, set()).add(run_seed(by_dir[d]))
    return "; ".join(c if s == {None} else
                     f"{c} seed{'s' if len(s) > 1 else ''} {', '.join(map(str, sorted(s)))}"
                     for c, s in seeds.items())


def _verdict(t, claim, by_cell, floor) -> str:
    if claim.rule == "none":
        return "- (no rule: the interval only)"
    words = RULE_WORDS[claim.rule].format(b=claim.bound)
    low = below_floor(claim, by_cell, floor)
    return qualified(f"{t['verdict']} ({words})", low, claim.plus + claim.minus, floor)


def question_rows(runs, load, floor=None, n_boot: int = N_BOOT) -> list[list[str]]:
    """A row per contrast of every question (per training-environment count where it asks)."""
    rows = []
    for i, q in enumerate(QUESTIONS, 1):
        data = "" if q.data is None else f" ({q.data} data)"
        if q.per_train_envs:
            counts = sorted({int(train_envs_of(m)) for m in pl.placed(runs, GATES) if run_cell(m) in q.cells
                             and data_variant_of(m) == q.data and train_envs_of(m) is not None})
            groups = [(f"{n} training envs" + _steps(q, question_runs(runs, q, n)), question_runs(runs, q, n),
                       n) for n in counts] or [("per training-environment count", [], None)]
        else:
            groups = [("", question_runs(runs, q), None)]
        first = True
        for where, mine, n in groups:
            by_cell = _by_cell(runs, q, mine)
            for c in q.claims:
                head = f"{i}. {q.text}{data}" if first else ""
                first = False
                contrast = ", ".join([f"`{c.contrast}`"] + [w for w in (where, data.strip(" ()")) if w])
                figure = _paper_at(c, n) if q.per_train_envs else c.paper
                t = evaluate_claim(c, by_cell, load, n_boot, reuse_single=True)
                if t is None:
                    missing = [x for x in dict.fromkeys(c.plus + c.minus) if not by_cell.get(x)]
                    why = f"not run ({', '.join(missing)})" if missing else "not run (no seed pairs)"
                    rows.append([head, contrast, why, "", figure, "", ""])
                    continue
                seeds, mean = seed_columns(t)
                rows.append([head, contrast, seeds, mean, figure, _runs_used(t, by_cell),
                             _verdict(t, c, by_cell, floor)])
    return rows


def convergence_row(runs) -> list[str]:
    """Epochs to each held-out level (the ``EpochsToLevel`` callback's record in metrics.json: the
    callback's small probe, not the protocol; no interval) of the first three questions' cells."""
    cells = set().union(*(q.cells for q in QUESTIONS if q.data is None and not q.per_train_envs))
    mine = [m for m in runs_of(runs, None) if run_cell(m) in cells and m.get("epochs_to_level")]
    parts = []
    for c, ms in group(mine).items():
        for m in ms:
            e = m["epochs_to_level"]
            seed = "" if run_seed(m) is None else f" seed {run_seed(m)}"
            parts.append(f"{c}{seed}: " + ", ".join(f"{k}% at {e[k]}" for k in sorted(e, key=float)))
    ours = ("; ".join(parts) + " (a level not listed was not reached)" if parts else
            "not run (no run of these cells carries epochs_to_level)")
    return ["Do they converge at different speeds?",
            "epochs to each held-out level (the training probe; its curves: Fig. 2b)", ours, "",
            "SO(2): 2-3x sooner", ", ".join(sorted({run_cell(m) for m in mine})),
            "- (the training probe, 20 problems by default: no interval)"]


def beyond_section(runs, load, floor=None, n_boot: int = N_BOOT) -> str:
    """The questions as a markdown table, the convergence row, and what the rows mean."""
    rows = question_rows(runs, load, floor, n_boot) + [convergence_row(runs)]
    asked = dict.fromkeys(q.data for q in QUESTIONS if q.data is not None)
    variants = "; ".join(f"`{v}`: {variant_words(v)}" for v in asked)
    legacy = ", ".join(f"`{d}` for `directions={k}`" for d, k in LEGACY_DATA_DIRS.items())
    return markdown(["question", "contrast", "ours, per seed [95% CI]", "across seeds", "paper", "runs used",
                     "verdict (rule on each seed's interval)"], rows) + (
        f"\n\nEach seed: the paired bootstrap over environments (B = {n_boot:,}), as in the orderings; "
        "a cell with one run is paired with every seed of the others ('against ... seed N'). Runs trained "
        f"on a data variant ({variants}, which the checkpoint records from the data's manifest; a "
        f"checkpoint older than that record is known by its data directory's name, {legacy}) answer only "
        "the question asked of that data, and are in no other table; there a cell written "
        f"`cell{ORDINARY}` is that cell trained on the ordinary data, and a contrast of four cells is the "
        "difference-in-differences on the same problems (is the treatment worth more on the variant?). "
        "Verdict: 'yes' when the rule holds on every seed's interval, 'no' when every seed contradicts it, "
        "else 'undecided'.")
