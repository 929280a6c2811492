"""The markdown report in the paper's layout, ours beside the paper's, and the PNG figures.

Tables: floors (Table floors, plus the floors measured on the same problems), two-by-two (global /
+ local geometry), replications (rigid body, DDPM), and the other cells (query-conditioned,
translation, the mechanisms against their own baseline); ``write_report`` adds the
compute-matched curves (curves.py: success against samples, network evaluations and seconds,
learned beside classical, each with its paired-bootstrap band) as a table and three figures.
The paper's orderings and the questions beyond it (beyond.py) are contrasts with paired-bootstrap
intervals over environments; runs trained on a data variant (``provenance.data_variant``) answer their
own question only.
Our cells are mean +/- SE across the runs given for that cell (``runs.cell_stat``); a cell with
no run reads "not run".
"""
from __future__ import annotations

from pathlib import Path

from ..eval.runs import (
    cell_stat,
    data_variant_of,
    group,
    on_heldout_problems,
    run_cell,
    run_epochs,
    train_envs_of,
)
from . import paper
from . import placement as pl
from .beyond import GATES, beyond_section
from .placement import at_paper_envs, clutter_of, on_full_protocol, placement_note, state_space_of
from .placement import what as _what
from .table import floor_rows, markdown

NOT_RUN = "not run"


def _ms(st, digits: int = 2) -> str:
    if st is None:
        return NOT_RUN
    return f"{st['mean']:.{digits}f} ± {st['se']:.{digits}f} (n={st['n']})" if st["n"] > 1 else \
        f"{st['mean']:.{digits}f}"


def _diff(a, b) -> str:
    if a is None or b is None:
        return NOT_RUN
    return f"{a['mean'] - b['mean']:+.2f}"


def paper_floors_table(runs) -> str:
    """Table floors in the paper's layout: each floor row over its runs' seeds, then the floors
    measured on the same problems (``table.floor_rows``)."""
    g = group(runs)
    rows = []
    for key in paper.FLOOR_ORDER:
        p = paper.FLOORS[key]
        rs = g.get(key, [])
        st = cell_stat(rs)
        clr = cell_stat(rs, "clearance")
        sec = cell_stat(rs, "seconds_per_query")
        dev = rs[0].get("device", "") if rs else ""
        ours = _ms(st)
        if st is None and key == "straight" and measured_floor(runs) is not None:
            ours = f"{measured_floor(runs):.2f} (the floor row below)"      # measured with the runs
        rows.append([p["label"], ours, f"{p['free']:.2f}", _ms(cell_stat(rs, "best_of_k")),
                     "-" if clr is None else f"{clr['mean']:+.3f}", f"{p['clearance']:+.3f}",
                     "-" if sec is None else f"{sec['mean']:.4f}", str(p["seconds"]), dev])
    rows += floor_rows([next((m for m in runs if m.get("floors")), {})])
    head = ["planner", "free % (ours)", "paper", "best-of-K % (ours)", "clearance (ours)", "paper",
            "s/query (ours, wall, as recorded)", "paper", "device"]
    note = ("Clearance: learned rows over all samples, classical rows over solved ones (Table floors). "
            "Classical timings are one query on one CPU core; learned rows are all samples of a query. "
            "s/query is the wall time each run recorded: no check can re-derive it from its files.")
    return markdown(head, rows) + "\n\n" + note


#: rows beyond the paper's two-by-two, placed only when one of their cells ran (no paper numbers):
#: the world frame with the symmetry by architecture (models/so3.py)
BEYOND_TWO_BY_TWO = {"world_equivariant": {"label": "world frame + SO(3) backbone (beyond the paper)",
                                           "cells": ("world_equivariant", "world_equivariant_local")}}


def two_by_two_table(runs) -> str:
    g = group(runs)
    rows, stats = [], {}
    for key, p in paper.TWO_BY_TWO.items():
        a, b = (cell_stat(g.get(c, [])) for c in p["cells"])
        stats[key] = (a, b)
        gain = _diff(b, a)
        rows.append([p["label"], _ms(a), f"{p['global']:.2f}", _ms(b), f"{p['local']:.2f}", gain,
                     f"{p['adds']:+.1f}"])
    for p in BEYOND_TWO_BY_TWO.values():
        a, b = (cell_stat(g.get(c, [])) for c in p["cells"])
        if a is not None or b is not None:
            rows.append([p["label"], _ms(a), "-", _ms(b), "-", _diff(b, a), "-"])
    (wa, wb), (ra, rb) = stats["world"], stats["reduced"]
    rows.append(["*the frame contributes*", _diff(ra, wa), "+36.5", _diff(rb, wb), "+24.8", "", ""])
    head = ["", "global only (ours)", "paper", "+ local (ours)", "paper", "geometry adds (ours)", "paper"]
    return markdown(head, rows)


def _by_condition(runs, label: str):
    """Replication rows: '20 ep.' takes runs with 20 epochs, the other row the longest runs above 20."""
    with_ep = [(run_epochs(m), m) for m in runs if run_epochs(m) is not None]
    if label.startswith("20 "):
        return [m for e, m in with_ep if e == 20]
    longer = [e for e, _ in with_ep if e > 20]
    return [m for e, m in with_ep if longer and e == max(longer)]


def measured_floor(runs):
    """The trivial floor (the space's ``floor_name`` entry of ``floors``) measured with any of these
    runs, or None."""
    for m in runs:
        fl = m.get("floors") or {}
        name = next((k for k in fl if k != "prior"), None)
        if name is not None:
            return fl[name]["free"]
    return None


def straight_floor(runs):
    """The point mass's floor on these runs' problems: measured with a run (``floors``), else the
    straight-line cell's rate, else None."""
    fl = measured_floor(runs)
    st = cell_stat(group(runs).get("straight", []))
    return fl if fl is not None else (st["mean"] if st else None)


def replications_table(runs) -> str:
    """Each condition's rows from the runs of its state space (rigid: the pose runs' metrics.json),
    with the floor measured on the same problems beside the paper's."""
    rows = []
    for key, p in paper.REPLICATIONS.items():
        mine = [m for m in runs if state_space_of(m) == p["space"]]
        g = group(mine)
        ours = measured_floor(mine)
        head = p["label"] + (f", floor {p['floor']}" if "floor" in p else "") + (
            f" (ours {ours:.2f})" if "floor" in p and ours is not None else "")
        rows.append([f"**{head}**", "", "", "", "", "", ""])
        for cond, (pw, pr, pgap) in p["rows"].items():
            w = cell_stat(_by_condition(g.get(p["cells"][0], []), cond))
            r = cell_stat(_by_condition(g.get(p["cells"][1], []), cond))
            rows.append([cond, _ms(w), f"{pw:.2f}", _ms(r), f"{pr:.2f}", _diff(r, w), f"{pgap:+.2f}"])
    return markdown(["condition", "world (ours)", "paper", "reduced (ours)", "paper", "gap (ours)", "paper"],
                    rows)


def other_cells_table(runs) -> str:
    g = group(runs)
    st = {c: cell_stat(v) for c, v in g.items()}
    rows = [["query_conditioned", _ms(st.get("query_conditioned")), "15.59",
             _diff(st.get("query_conditioned"), st.get("world")), "+1.01 over world"],
            ["translation", _ms(st.get("translation")), "-", _diff(st.get("translation"), st.get("world")),
             f"+{paper.TRANSLATION_SPLIT['translations']} over world (scaling grid)"],
            ["world_se3_aug", _ms(st.get("world_se3_aug")), "17.5",
             _diff(st.get("world_se3_aug"), st.get("world")),
             f"at most +{paper.WORLD_SE3_AUG_MAX_GAIN} over world"]]
    for c, gain in paper.MECHANISMS.items():
        rows.append([c, _ms(st.get(c)), "-", _diff(st.get(c), st.get("reduced")), f"+{gain} over reduced"])
    return markdown(["cell", "free % (ours)", "paper", "gain (ours)", "paper gain"], rows)


def clutter_table(runs) -> str:
    """Reduced - world at each clutter density (runs evaluated with ``--clutter N``)."""
    by = group([m for m in runs if clutter_of(m) is not None], key=lambda m: int(clutter_of(m)))
    rows = []
    for n in sorted(set(by) | set(paper.CLUTTER_GAP) | {16}):
        g = group(by.get(n, []))
        w, r = cell_stat(g.get("world", [])), cell_stat(g.get("reduced", []))
        p = paper.CLUTTER_GAP.get(n)
        rows.append([str(n), _ms(w), _ms(r), _diff(r, w), "-" if p is None else f"+{p}"])
    return markdown(["obstacles", "world (ours)", "reduced (ours)", "gap (ours)", "paper gap"], rows)


PAPER_SCALING_ENVS = (20, 60, 125, 250)


def scaling_table(runs) -> str:
    """World and reduced against the number of training environments (runs tagged train_envs)."""
    by = group([m for m in runs if train_envs_of(m) is not None], key=lambda m: int(train_envs_of(m)))
    gaps = dict(zip(PAPER_SCALING_ENVS, paper.SCALING_GAPS))
    rows = []
    for n in sorted(set(by) | set(PAPER_SCALING_ENVS)):
        g = group(by.get(n, []))
        w, r = cell_stat(g.get("world", [])), cell_stat(g.get("reduced", []))
        pw, pr = paper.SCALING["world"].get(n), paper.SCALING["reduced"].get(n)
        rows.append([str(n), _ms(w), "-" if pw is None else f"{pw}", _ms(r), "-" if pr is None else f"{pr}",
                     _diff(r, w), "-" if n not in gaps else f"+{gaps[n]}"])
    table = markdown(["training envs", "world (ours)", "paper", "reduced (ours)", "paper", "gap (ours)",
                      "paper gap (seed-matched)"], rows)
    return table + ("\n\nThe paper's grid holds 20 epochs fixed; ours holds the run's own epoch budget "
                    "fixed across env counts.")


def residual_table(runs) -> str:
    """r (SO(2) rolls and SE(3), K = 9 and 32), the budget share and the scene-code spread per run;
    runs that would share a row label (seeds of one cell) are told apart by their training seed."""
    from ..eval.orderings import run_seed
    rows, kept = [], []
    for m in runs:
        res = {(r["action"], r["K"]): r for r in m.get("residual", [])}
        if not res and "scene_code_std" not in m:
            continue
        cell = m.get("cell", "?")
        pr = paper.RESIDUAL.get(cell, {})
        label = cell if at_paper_envs(m) else f"{cell}, {train_envs_of(m)} envs"

        def cellv(a, k):
            return f"{res[(a, k)]['r']:.4f}" if (a, k) in res else NOT_RUN
        b = res.get(("so2", 9))
        sc = m.get("scene_code_std")
        rows.append([label, cellv("so2", 9), cellv("so2", 32), str(pr.get("so2", "-")), cellv("se3", 9),
                     cellv("se3", 32), str(pr.get("se3", "-")),
                     "-" if b is None else f"{b['budget_share']:.1e}",
                     "-" if sc is None else f"{sc['mean']:.6f}"])
        kept.append(m)
    if not rows:
        return "No residual placed (why, below)."
    labels = [r[0] for r in rows]
    for r, m in zip(rows, kept):
        if labels.count(r[0]) > 1 and run_seed(m) is not None:
            r[0] = f"{r[0]}, seed {run_seed(m)}"
    head = ["cell", "r SO(2) K=9", "K=32", "paper", "r SE(3) K=9", "K=32", "paper",
            "budget share (SO(2), K=9)",
            "scene-code std within env"]
    return markdown(head, rows) + (
        f"\n\nPaper: the reduced model's budget is under {paper.BUDGET_SHARE_MAX:g} of "
        "|f|^2; the world model's scene-code std is 0.000000.")


def epochs_to_level_table(runs) -> str:
    """First epoch each run reached each held-out free level, and unconstrained / SO(2) per level."""
    g = group([m for m in runs if m.get("epochs_to_level")])
    if not g:
        return "No epochs-to-level record placed (why, below; train with the EpochsToLevel callback)."
    levels = sorted({k for ms in g.values() for m in ms for k in m["epochs_to_level"]}, key=float)
    rows = []
    first = {c: ms[0]["epochs_to_level"] for c, ms in g.items()}
    for c, e in first.items():
        rows.append([c] + [str(e.get(k, "-")) for k in levels])
    if "reduced" in first and "reduced_so2" in first:
        a, b = first["reduced"], first["reduced_so2"]
        ratio = [f"{a[k] / b[k]:.1f}x" if k in a and k in b and b[k] else "-" for k in levels]
        rows.append(["*reduced / reduced_so2*"] + ratio)
    return markdown(["cell"] + [f"{k}%" for k in levels], rows) + (
        "\n\nPaper: the SO(2) backbone reaches any level 2-3x sooner than the unconstrained model "
        "in the same frame.")


def split_runs(runs: list[dict]) -> tuple[list[dict], list[dict]]:
    """(main, held-out): the point-mass runs of the paper's main setting (its full protocol: the
    500 held-out problems at 40 obstacles, 20 x 8 for a learned planner; models trained on 60
    environments), and every full-protocol point-mass run (for the scaling grid and the other
    environment counts), of models trained on the ordinary data (a data variant's run answers
    its question beyond the paper only). Runs in another state space go to the replications table
    only."""
    heldout = [m for m in runs if clutter_of(m) is None and on_full_protocol(m)
               and state_space_of(m) == "r3" and data_variant_of(m) is None]
    return [m for m in heldout if at_paper_envs(m)], heldout


def other_runs_table(runs) -> str:
    """The runs no paper table takes (subsets, seen scenes, other samples or steps), each with
    what it is, so that they are shown without being placed beside the paper's figures."""
    from ..eval.provenance import label
    rows = []
    for m in runs:
        prov = m.get("provenance")
        if not prov or on_full_protocol(m) or clutter_of(m) is not None:
            continue
        rows.append([m.get("cell", "?"), label(prov), str(train_envs_of(m) or "-"), str(run_epochs(m) or "-"),
                     f"{m['free']:.2f}", f"{m['best_of_k']:.2f}", f"`{m.get('dir', '?')}`"])
    if not rows:
        return "None: every run given is on the paper's protocol (or in the clutter sweep)."
    return markdown(["cell", "problems", "training envs", "epochs", "free %", "best-of-K %", "run"], rows)


def other_env_two_by_twos(heldout) -> list[str]:
    """A two-by-two per other training-environment count that has any of its cells, so a grid at
    another count (the paper's 20-environment cell, say) is tabled, never folded into the paper's."""
    cells = {c for p in paper.TWO_BY_TWO.values() for c in p["cells"]}
    by = group([m for m in heldout if not at_paper_envs(m)], key=lambda m: int(train_envs_of(m)))
    out = []
    for n in sorted(by):
        if any(m.get("cell") in cells for m in by[n]):
            out += [f"## Table two-by-two at {n} training environments (the paper's is at "
                    f"{paper.TRAIN_ENVS}, converged)", two_by_two_table(by[n])]
    return out


def check_one_configuration_per_cell(runs) -> None:
    """ValueError unless the runs a table averages as seeds of one cell are seeds of one training
    configuration: runs of one cell, state space and training-environment count on the full
    protocol must agree in everything but the seeds (epochs included, except for the rigid rows,
    which the replications table splits by epochs), as ``compare --seeds`` requires. Runs trained
    on a data variant (``provenance.data_variant``) are a cell of their own. Nor may a cell hold two
    runs of one training seed (at one epoch count) evaluated alike (planner and protocol but for
    the sampling seed): a shipped checkpoint's evaluation beside a retrain of its seed is one seed
    twice, which the tables would average as two. One checkpoint evaluated with and without
    guidance, say, is two evaluations, as before."""
    import json

    from ..eval.orderings import run_seed
    from ..eval.provenance import config_key, first_difference
    seen: dict = {}
    seeds: dict = {}
    for m in runs:
        prov = m.get("provenance")
        if not prov or not prov.get("training") or not on_full_protocol(m):
            continue
        key = config_key(prov).get("training") or {}
        if state_space_of(m) != "r3":
            key = {k: v for k, v in key.items() if k not in ("epochs", "steps")}
        group = (run_cell(m), state_space_of(m), train_envs_of(m), data_variant_of(m))
        if group in seen:
            diff = first_difference(seen[group][0], key)
            if diff:
                raise ValueError(f"report: cell {group[0]!r} has runs of two configurations "
                                 f"({seen[group][1]} and {m.get('dir', '?')} differ in training.{diff}); "
                                 f"give them different --cell names or report them apart")
        else:
            seen[group] = (key, m.get("dir", "?"))
        if run_seed(m) is not None:
            alike = json.dumps({k: v for k, v in config_key(prov).items() if k != "training"}, sort_keys=True,
                               default=str)
            one = (*group, run_seed(m), prov["training"].get("epochs"), alike)
            if one in seeds:
                raise ValueError(f"report: cell {group[0]!r} is given two runs of training seed "
                                 f"{run_seed(m)} ({seeds[one]} and {m.get('dir', '?')}): one seed, not two; "
                                 f"give one of them, or the other a different --cell name")
            seeds[one] = m.get("dir", "?")


def _table_cells() -> dict:
    """The cells each table or figure draws, for its placement gate."""
    from ..eval.orderings import CLAIMS
    from .plots import MECHANISM_BASE, TEASER_CELLS
    two = {c for p in (*paper.TWO_BY_TWO.values(), *BEYOND_TWO_BY_TWO.values()) for c in p["cells"]}
    return {"floors": set(paper.FLOOR_ORDER), "two_by_two": two,
            "replications": {c for p in paper.REPLICATIONS.values() for c in p["cells"]},
            "other": {"query_conditioned", "translation", "world_se3_aug", "world", "reduced",
                      *paper.MECHANISMS},
            "orderings": {c for cl in CLAIMS for c in cl.plus + cl.minus},
            "world_reduced": {"world", "reduced"},
            "teaser": set(TEASER_CELLS) | set(MECHANISM_BASE) | {"straight"}}


def _replication_envs(m):
    """The point-mass rows (DDPM) are at the paper's 60 environments; another space's at any count."""
    return pl.paper_envs(m) if state_space_of(m) == "r3" else None


def _with_residual(m):
    return None if m.get("residual") or "scene_code_std" in m else (
        "no residual in its metrics.json (evaluated with --no-residual, or not a learned point-mass planner)")


def gates() -> dict:
    """Each table's and figure's placement gates (placement.py), by section name."""
    c = _table_cells()
    return {
        "floors": (*pl.MAIN, pl.cells(c["floors"], "Table floors")),
        "two_by_two": (*pl.MAIN, pl.cells(c["two_by_two"], "the two-by-two")),
        "replications": (pl.full_protocol, pl.no_clutter, pl.ordinary_data,
                         pl.cells(c["replications"], "the replications"),
                         _replication_envs),
        "other": (*pl.MAIN, pl.cells(c["other"], "this table")),
        "orderings": (*pl.MAIN, pl.cells(c["orderings"], "any ordering"), pl.with_results_file),
        "scaling": (*pl.HELDOUT, pl.with_train_envs, pl.cells(c["world_reduced"], "this table")),
        "clutter": (pl.point_mass, pl.clutter_only, pl.ordinary_data,
                    pl.cells(c["world_reduced"], "this table")),
        "beyond": GATES,
        "residual": (*pl.HELDOUT, _with_residual),
        "epochs_to_level": (*pl.MAIN, pl.carries("epochs_to_level", "epochs-to-level record")),
        "other_problems": (lambda m: None if not on_full_protocol(m) and clutter_of(m) is None else
                           "on the paper's protocol (placed in the tables above)",),
        "fig1": (*pl.MAIN, pl.cells(c["teaser"], "Fig. 1")),
        "fig2a": (*pl.HELDOUT, pl.with_train_envs),
        "fig2b": (*pl.MAIN, pl.carries("history", "held-out training curve (history)")),
    }


def one_count_cells(runs) -> dict:
    """{dir: reason} for Fig. 2a's runs whose cell was given at one training-environment count only."""
    by = group([m for m in runs if train_envs_of(m) is not None])
    return {m.get("dir", "?"): f"cell {c} at one training-environment count only (a curve needs two)"
            for c, ms in by.items() if len({int(train_envs_of(m)) for m in ms}) < 2 for m in ms}


PAPER_FIGURES = {"fig1": ("fig1_teaser.png", "teaser"), "fig2a": ("fig2a_scaling.png", "scaling"),
           "fig2b": ("fig2b_epochs.png", "epochs")}


def figure_placements(runs) -> dict:
    """{figure: (placed runs, the placement note)} for the paper's three figures."""
    g = gates()
    out = {}
    for key in PAPER_FIGURES:
        extra = one_count_cells(pl.placed(runs, g[key])) if key == "fig2a" else None
        mine = [m for m in pl.placed(runs, g[key]) if not extra or m.get("dir", "?") not in extra]
        out[key] = (mine, placement_note(runs, g[key], extra))
    return out


def render(runs: list[dict], curves=None) -> str:
    """The whole report as markdown. Tables use only runs on the 500 held-out problems; runs with
    ``--clutter`` go to the clutter table, runs tagged with a training-environment count other
    than the paper's 60 to the scaling table, a two-by-two of their own count and the residual
    table (labelled with the count), and runs on other problems (e.g. unseen pairs in training
    scenes) are listed but never averaged into a cell. Under each table and figure, which runs it
    placed and why it left each other run out (placement.py)."""
    check_one_configuration_per_cell(runs)
    all_runs = runs
    others = [m for m in all_runs if state_space_of(m) != "r3" and clutter_of(m) is None
              and on_full_protocol(m)]      # the replications' figures are over their 500 problems
    runs, heldout = split_runs(runs)
    g = gates()

    def note(key: str) -> str:
        return placement_note(all_runs, g[key])

    def line(m) -> str:
        other = "" if on_full_protocol(m) or clutter_of(m) is not None else (
            f", **other problems** ({_what(m)}; not in the paper's tables)")
        clutter = f", clutter {clutter_of(m)}" if clutter_of(m) is not None else ""
        envs = "" if at_paper_envs(m) else f", trained on {train_envs_of(m)} environments"
        space = "" if state_space_of(m) == "r3" else f", state space {state_space_of(m)}"
        space += "" if data_variant_of(m) is None else f", **trained on the {data_variant_of(m)} data**"
        return (f"- `{m.get('dir', '?')}`: cell `{m.get('cell', '?')}`{space}{envs}, {m.get('queries', '?')} "
                f"queries x {m.get('samples_per_query', '?')} samples{clutter}{other}, "
                f"device {m.get('device', '?')}")

    dirs = "\n".join(line(m) for m in all_runs)
    figs = figure_placements(all_runs)
    figures = "\n\n".join(f"![{name}]({file})\n\n{key}: {figs[key][1]}"
                           for key, (file, name) in PAPER_FIGURES.items())
    return "\n\n".join([
        "# lit_symplan report: ours beside the paper",
        "Runs:\n" + (dirs or "(none)"),
        "## Table floors: the same held-out problems solved other ways", paper_floors_table(runs),
        note("floors"),
        "## Table two-by-two: local geometry against the query frame", two_by_two_table(runs),
        note("two_by_two"),
        *other_env_two_by_twos(heldout),
        "## Table replications", replications_table(runs + others), note("replications"),
        "## Other cells", other_cells_table(runs), note("other"),
        "## The paper's orderings, tested (seed-matched, paired bootstrap over environments)",
        orderings_section(pl.placed(all_runs, g["orderings"]), straight_floor(runs)), note("orderings"),
        "## Scaling: training environments (Fig. 2a)", scaling_table(heldout), note("scaling"),
        "## Clutter sweep: freshly generated layouts",
        clutter_table([m for m in all_runs if state_space_of(m) == "r3" and data_variant_of(m) is None]),
        note("clutter"),
        "## Non-equivariance residual and the symmetrisation budget", residual_table(heldout),
        note("residual"),
        "## Epochs to level", epochs_to_level_table(runs), note("epochs_to_level"),
        "## Beyond the paper: the experiment it would run next (paired bootstrap over environments)",
        beyond_section(all_runs, _results_loader(), straight_floor(runs)), note("beyond"),
        "## Runs on other problems (in no paper table)", other_runs_table(all_runs),
        "## Figures", figures,
    ] + ([] if curves is None else [compute_matched_section(curves)])) + "\n"


def _results_loader():
    """run -> its results mapping, each file read once per report."""
    from ..eval.results import load_results
    cache: dict = {}

    def load(m):
        if m["dir"] not in cache:
            cache[m["dir"]] = load_results(Path(m["dir"]) / "results.npz")
        return cache[m["dir"]]
    return load


def orderings_section(runs, floor=None) -> str:
    """orderings.orderings_table over the runs placed in it (those with their results file: the
    bootstrap needs the per-environment counts, which metrics.json does not hold); ``floor``: the
    straight line's rate on the same problems, against which a verdict is qualified."""
    from .orderings_table import orderings_table
    if not runs:
        return "No ordering tested: no run was placed (why, below)."
    return orderings_table(runs, _results_loader(), floor=floor)


def compute_matched_section(curves) -> str:
    """The compute-matched table (curves.curves_table) and its three figures."""
    from .curve_plots import FIGURES
    from .table import curves_table
    figs = "\n\n".join(f"![{name[:-4]}]({name})" for name in FIGURES)
    return "## Compute-matched curves: success against samples, network evaluations and seconds\n\n" + \
        curves_table(curves) + "\n\n" + figs


def write_report(runs: list[dict], out) -> Path:
    """report.md and the PNG figures (the paper's three, the three compute-matched ones) into out/."""
    from ..data.shards import atomic_write_text
    from . import plots
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    from ..eval.curves import collect_curves
    from .curve_plots import FIGURES
    # the curves compare planners on the same problems, whatever their number (not a paper table)
    curves = collect_curves([m for m in runs if clutter_of(m) is None and on_heldout_problems(m)])
    text = render(runs, curves)
    atomic_write_text(out / "report.md", text)
    for key, (mine, why) in figure_placements(runs).items():
        file, draw = PAPER_FIGURES[key]
        fig = getattr(plots, draw)(mine) if mine else plots.nothing_placed(file, why)
        plots.save(fig, out / file)
    for name, draw in FIGURES.items():
        plots.save(draw(curves), out / name)
    return out / "report.md"
