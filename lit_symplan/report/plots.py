"""The paper's figures with matplotlib (Agg), ours beside theirs.

* ``teaser(runs)`` (Fig. 1): top, free rate of world / query_conditioned / reduced with the straight
  line dashed; bottom, each mechanism's gain over its own baseline (roll aug and FA and the SO(2)
  backbone over reduced). Paper values as black ticks.
* ``scaling(runs)`` (Fig. 2a): free rate against training environments (the checkpoint's, from
  provenance).
* ``epochs(runs)`` (Fig. 2b): held-out free rate against epochs from the training curves, one
  colour per cell and its seeds as a band.
Each returns a Figure; cells with no runs are left out and said so in the title.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..data.shards import atomic_write_bytes  # noqa: E402
from ..eval.runs import cell_stat, group  # noqa: E402
from . import paper  # noqa: E402

TEASER_CELLS = ("world", "query_conditioned", "reduced")
MECHANISM_BASE = {"reduced_roll_aug": "reduced", "reduced_fa": "reduced", "reduced_so2": "reduced"}


def _straight(runs) -> float | None:
    for m in runs:
        if m.get("floors"):
            return m["floors"]["straight"]["free"]
    st = cell_stat(group(runs).get("straight", []))
    return st["mean"] if st else None


def _colours(cells) -> dict:
    """One colour per cell, stable across the figures of one report (tab20 holds 20 cells)."""
    cmap = plt.get_cmap("tab20")
    return {c: cmap(i % 20) for i, c in enumerate(sorted(set(cells)))}


def _legend_outside(ax) -> None:
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0, frameon=False)


def teaser(runs: list[dict]):
    g = group(runs)
    fig, (top, bot) = plt.subplots(2, 1, figsize=(7.5, 6.5), gridspec_kw=dict(height_ratios=[3, 2]))
    ys = np.arange(len(TEASER_CELLS))
    missing, drawn = [], 0
    for i, c in enumerate(TEASER_CELLS):
        st = cell_stat(g.get(c, []))
        if st:
            top.barh(i, st["mean"], xerr=st["se"], color="#4c72b0", alpha=0.85,
                     label=None if drawn else ("ours (mean ± SE over seeds)" if st["n"] > 1 else "ours"))
            drawn += 1
            top.plot([st["mean"]], [i], "o", color="#4c72b0", ms=4)       # a 0.0 bar still shows
            top.text(st["mean"] + 1, i, f"{st['mean']:.1f}", va="center", fontsize=8)
        else:
            missing.append(c)
        if c in paper.TEASER:
            top.plot([paper.TEASER[c]] * 2, [i - 0.4, i + 0.4], color="k", lw=2,
                     label="paper" if c == next(k for k in TEASER_CELLS if k in paper.TEASER) else None)
    s = _straight(runs)
    if s is not None:
        top.axvline(s, ls="--", color="gray", label=f"straight line (ours {s:.1f})")
    top.axvline(paper.FLOORS["straight"]["free"], ls=":", color="k", label="straight line (paper 15.6)")
    top.set_yticks(ys, TEASER_CELLS)
    top.set_xlabel("held-out free (%)")
    _legend_outside(top)
    top.set_title("frame vs world" + (f"\n(none placed: {', '.join(missing)}; report.md says why)"
                                      if missing else ""), fontsize=9)
    mech = list(MECHANISM_BASE)
    missing = []
    for j, c in enumerate(mech):
        a, b = cell_stat(g.get(c, [])), cell_stat(g.get(MECHANISM_BASE[c], []))
        if a and b:
            gain = a["mean"] - b["mean"]
            bot.barh(j, gain, xerr=np.hypot(a["se"], b["se"]), color="#55a868",
                     label="ours" if j == len(missing) else None)
            bot.plot([gain], [j], "o", color="#55a868", ms=4)
        else:
            missing.append(c)
        bot.plot([paper.MECHANISMS[c]] * 2, [j - 0.4, j + 0.4], color="k", lw=2,
                 label="paper" if j == 0 else None)
    bot.axvline(0, color="k", lw=0.5)
    bot.set_yticks(np.arange(len(mech)), ["roll augmentation", "frame averaging", "SO(2) backbone"])
    bot.set_xlabel("gain over reduced (points)")
    _legend_outside(bot)
    not_run = f"\n(none placed: {', '.join(missing)} or its base)" if missing else ""
    bot.set_title("mechanisms for the residual roll" + not_run, fontsize=9)
    fig.tight_layout()
    return fig


def scaling(runs: list[dict]):
    from ..eval.runs import train_envs_of
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    by = group([m for m in runs if train_envs_of(m) is not None])
    colours = _colours(by)
    shown = []
    for c in sorted(by):
        pts = group(by[c], key=lambda m: int(train_envs_of(m)))
        if len(pts) < 2:                 # a cell at one env count is not a scaling curve
            continue
        xs = sorted(pts)
        st = [cell_stat(pts[x]) for x in xs]
        n = max(s["n"] for s in st)
        ax.errorbar(xs, [s["mean"] for s in st], yerr=[s["se"] for s in st], marker="o", color=colours[c],
                    capsize=2, label=f"{c} (ours, {n} seed{'s' if n > 1 else ''})")
        shown.append(c)
    for c, d in paper.SCALING.items():
        ax.plot(list(d), list(d.values()), "k--" if c == "world" else "k-", marker="s", alpha=0.5,
                label=f"{c} (paper end points)")
    ax.set_xscale("log")
    ticks = sorted({20, 60, 125, 250} | {int(train_envs_of(m)) for c in shown for m in by[c]})
    ax.set_xticks(ticks, [str(t) for t in ticks])
    ax.minorticks_off()
    ax.set_xlabel("training environments")
    ax.set_ylabel("held-out free (%)")
    ax.set_title("free vs training environments" + ("" if shown else " (no cell at two or more env counts)"),
                 fontsize=9)
    _legend_outside(ax)
    fig.tight_layout()
    return fig


def seed_band(histories: list[list[dict]]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(epochs, mean, low, high) over the seeds' held-out curves, on the epochs every seed has;
    low/high are the mean -/+ the SE across seeds (equal to the mean for one seed)."""
    common = sorted(set.intersection(*[{int(p["epoch"]) for p in h} for h in histories]))
    vals = np.array([[next(p["free"] for p in h if int(p["epoch"]) == e) for e in common] for h in histories],
                    float)
    mean = vals.mean(0)
    se = vals.std(0, ddof=1) / np.sqrt(len(vals)) if len(vals) > 1 else np.zeros_like(mean)
    return np.array(common), mean, mean - se, mean + se


def epochs(runs: list[dict]):
    """Held-out free rate against epochs: one colour per cell, its seeds as a band (mean ± SE)
    around their mean, integer epoch ticks, the legend outside the data."""
    from matplotlib.ticker import MaxNLocator
    fig, ax = plt.subplots(figsize=(7, 3.8))
    by = group([m for m in runs if m.get("history")])
    colours = _colours(by)
    for c in sorted(by):
        hs = [m["history"] for m in by[c]]
        e, mean, lo, hi = seed_band(hs)
        if not len(e):
            continue
        ax.plot(e, mean, marker=".", color=colours[c],
                label=f"{c} ({len(hs)} seed{'s' if len(hs) > 1 else ''})")
        if len(hs) > 1:
            ax.fill_between(e, lo, hi, color=colours[c], alpha=0.2, lw=0)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("epochs trained")
    ax.set_ylabel("held-out free (%)")
    ax.set_title("free vs epochs" + ("" if by else " (no training curves in these runs)")
                 + ("; bands: ± SE across seeds" if any(len(v) > 1 for v in by.values()) else ""), fontsize=9)
    if by:
        _legend_outside(ax)
    fig.tight_layout()
    return fig


def nothing_placed(name: str, why: str):
    """A figure that says it has nothing of the runs given to draw, and why, instead of drawing the
    paper's marks alone (``why``: the report's placement note)."""
    import textwrap
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.axis("off")
    text = textwrap.fill(why.strip("*").replace("`", ""), 90)      # markdown marks read as noise here
    ax.text(0.5, 0.6, f"{name}: none of the runs given is placed in this figure", ha="center", va="center",
            fontsize=10, weight="bold", transform=ax.transAxes)
    ax.text(0.5, 0.3, text, ha="center", va="center", fontsize=7, transform=ax.transAxes, wrap=True)
    return fig


def save(fig, path) -> None:
    """Write the figure atomically (a killed report leaves the old file, not half a PNG)."""
    path = Path(path)
    atomic_write_bytes(path, lambda f: fig.savefig(f, dpi=130, format=path.suffix.lstrip(".") or "png"))
    plt.close(fig)
