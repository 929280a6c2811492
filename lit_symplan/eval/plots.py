"""The paper's figures with matplotlib (Agg), ours beside theirs.

* ``teaser(runs)`` (Fig. 1): top, free rate of world / query_conditioned / reduced with the straight
  line dashed; bottom, each mechanism's gain over its own baseline (roll aug and FA and the SO(2)
  backbone over reduced). Paper values as black ticks.
* ``scaling(runs)`` (Fig. 2a): free rate against training environments (``tags.train_envs``).
* ``epochs(runs)`` (Fig. 2b): held-out free rate against epochs from the training curves.
Each returns a Figure; cells with no runs are left out and said so in the title.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..data.shards import atomic_write_bytes  # noqa: E402
from . import paper  # noqa: E402
from .runs import cell_stat, group, run_cell  # noqa: E402

TEASER_CELLS = ("world", "query_conditioned", "reduced")
MECHANISM_BASE = {"reduced_roll_aug": "reduced", "reduced_fa": "reduced", "reduced_so2": "reduced"}


def _straight(runs) -> float | None:
    for m in runs:
        if m.get("floors"):
            return m["floors"]["straight"]["free"]
    st = cell_stat(group(runs).get("straight", []))
    return st["mean"] if st else None


def teaser(runs: list[dict]):
    g = group(runs)
    fig, (top, bot) = plt.subplots(2, 1, figsize=(6, 6), gridspec_kw=dict(height_ratios=[3, 2]))
    ys = np.arange(len(TEASER_CELLS))
    missing = []
    for i, c in enumerate(TEASER_CELLS):
        st = cell_stat(g.get(c, []))
        if st:
            top.barh(i, st["mean"], xerr=st["se"], color="#4c72b0", alpha=0.85)
            top.text(st["mean"] + 1, i, f"{st['mean']:.1f}", va="center", fontsize=8)
        else:
            missing.append(c)
        if c in paper.TEASER:
            top.plot([paper.TEASER[c]] * 2, [i - 0.4, i + 0.4], color="k", lw=2)
    s = _straight(runs)
    if s is not None:
        top.axvline(s, ls="--", color="gray", label=f"straight line (ours {s:.1f})")
    top.axvline(paper.FLOORS["straight"]["free"], ls=":", color="k", label="straight line (paper 15.6)")
    top.set_yticks(ys, TEASER_CELLS)
    top.set_xlabel("held-out free (%)")
    top.legend(fontsize=7, loc="lower right")
    top.set_title("frame vs world" + (f"  (not run: {', '.join(missing)})" if missing else ""), fontsize=9)
    mech = list(MECHANISM_BASE)
    missing = []
    for j, c in enumerate(mech):
        a, b = cell_stat(g.get(c, [])), cell_stat(g.get(MECHANISM_BASE[c], []))
        if a and b:
            bot.barh(j, a["mean"] - b["mean"], xerr=np.hypot(a["se"], b["se"]), color="#55a868")
        else:
            missing.append(c)
        bot.plot([paper.MECHANISMS[c]] * 2, [j - 0.4, j + 0.4], color="k", lw=2)
    bot.axvline(0, color="k", lw=0.5)
    bot.set_yticks(np.arange(len(mech)), ["roll aug*", "frame averaging", "SO(2) backbone"])
    bot.set_xlabel("gain over reduced (points); black: paper")
    not_run = f"  (not run: {', '.join(missing)})" if missing else ""
    bot.set_title("mechanisms for the residual roll" + not_run,
                  fontsize=9)
    fig.tight_layout()
    return fig


def scaling(runs: list[dict]):
    fig, ax = plt.subplots(figsize=(5, 3.5))
    by = group([m for m in runs if (m.get("tags") or {}).get("train_envs") is not None])
    shown = []
    for c in sorted(by):
        pts = group(by[c], key=lambda m: int(m["tags"]["train_envs"]))
        if len(pts) < 2:                 # a cell at one env count is not a scaling curve
            continue
        xs = sorted(pts)
        st = [cell_stat(pts[x]) for x in xs]
        ax.errorbar(xs, [s["mean"] for s in st], yerr=[s["se"] for s in st], marker="o", label=f"{c} (ours)")
        shown.append(c)
    for c, d in paper.SCALING.items():
        ax.plot(list(d), list(d.values()), "k--" if c == "world" else "k-", marker="s", alpha=0.5,
                label=f"{c} (paper end points)")
    ax.set_xscale("log")
    ticks = sorted({20, 60, 125,
                    250} | {x for c in shown for x in group(by[c],
                                                            key=lambda m: int(m["tags"]["train_envs"]))})
    ax.set_xticks(ticks, [str(t) for t in ticks])
    ax.minorticks_off()
    ax.set_xlabel("training environments")
    ax.set_ylabel("held-out free (%)")
    ax.set_title("free vs training environments" + ("" if shown else " (no cell at two or more env counts)"),
                 fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def epochs(runs: list[dict]):
    fig, ax = plt.subplots(figsize=(5, 3.5))
    shown = 0
    for m in runs:
        h = m.get("history") or []
        if not h:
            continue
        e = [p["epoch"] for p in h]
        ax.plot(e, [p["free"] for p in h], marker=".", label=f"{run_cell(m)}")
        shown += 1
    ax.set_xlabel("epoch")
    ax.set_ylabel("held-out free (%)")
    ax.set_title("free vs epochs" + ("" if shown else " (no training curves in these runs)"), fontsize=9)
    if shown:
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def save(fig, path) -> None:
    """Write the figure atomically (a killed report leaves the old file, not half a PNG)."""
    path = Path(path)
    atomic_write_bytes(path, lambda f: fig.savefig(f, dpi=130, format=path.suffix.lstrip(".") or "png"))
    plt.close(fig)
