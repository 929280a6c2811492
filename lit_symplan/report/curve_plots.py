"""Figures of the compute-matched curves (curves.collect_curves), matplotlib Agg.

    success_vs_samples(c)   best-of-N against N; classical planners as level lines
    free_vs_nfe(c)          free rate against network evaluations per sample (log 2 axis);
                            classical planners as level lines (no network)
    success_vs_seconds(c)   success against seconds per query (log axis); learned curves run over
                            the step counts, classical planners are points

Every curve carries its band (shaded; error bars on single points).
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

CLASSICAL_STYLE = dict(ls="--", lw=1.2)
# classical planners at the same level (RRT-Connect and the expert both at 100%) stay visible
LEVEL_STYLES = [dict(ls="--", lw=2.4), dict(ls=":", lw=1.6), dict(ls="-.", lw=1.2),
                dict(ls=(0, (1, 3)), lw=2.0)]
YLIM = (0, 105)


def _colors(n):
    cmap = plt.get_cmap("tab10")
    return [cmap(i % 10) for i in range(n)]


def _empty(ax, what):
    ax.text(0.5, 0.5, f"no runs with {what}", ha="center", va="center", transform=ax.transAxes)


def _level_line(ax, c, color, i):
    ax.axhline(c.y[0], color=color, label=f"{c.label} ({c.kind}) {c.y[0]:.1f}%",
               **LEVEL_STYLES[i % len(LEVEL_STYLES)])
    ax.axhspan(c.lo[0], c.hi[0], color=color, alpha=0.12, lw=0)


def success_vs_samples(c):
    fig, ax = plt.subplots(figsize=(6, 4))
    if not c.best_of_n:
        _empty(ax, "results")
    for i, (curve, color) in enumerate(zip(c.best_of_n, _colors(len(c.best_of_n)))):
        if len(curve.x) == 1:
            _level_line(ax, curve, color, i)
            continue
        style = {} if curve.kind == "learned" else CLASSICAL_STYLE
        ax.plot(curve.x, curve.y, marker=".", color=color, label=f"{curve.label} ({curve.kind})", **style)
        ax.fill_between(curve.x, curve.lo, curve.hi, color=color, alpha=0.2, lw=0)
    from matplotlib.ticker import MaxNLocator
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))      # N counts samples: whole numbers only
    return _finish(fig, ax, "samples drawn per query, N (exact best-of-N)",
                   "success: a free path among them (%)", "success against samples per query",
                   bool(c.best_of_n))


def _finish(fig, ax, xlabel: str, ylabel: str, title: str, legend: bool):
    """The labels, range, title and legend every curve figure shares."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_ylim(*YLIM)
    ax.set_title(title, fontsize=9)
    if legend:
        ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return fig


def free_vs_nfe(c):
    fig, ax = plt.subplots(figsize=(6, 4))
    learned = [k for k in c.nfe if k.kind == "learned"]
    if not c.nfe:
        _empty(ax, "results")
    for i, (curve, color) in enumerate(zip(c.nfe, _colors(len(c.nfe)))):
        if curve.kind != "learned":
            _level_line(ax, curve, color, i)
            continue
        ax.plot(curve.x, curve.y, marker="o", ms=3, color=color, label=f"{curve.label} (learned)")
        ax.fill_between(curve.x, curve.lo, curve.hi, color=color, alpha=0.2, lw=0)
    xs = sorted({float(x) for k in learned for x in k.x})
    if xs and min(xs) > 0:
        ax.set_xscale("log", base=2)
        ax.set_xticks(xs, [f"{x:g}" for x in xs])
        ax.minorticks_off()
    return _finish(fig, ax, "network evaluations per sample (NFE)",
                   "free samples (%); classical: solved (%)", "free rate against network evaluations",
                   bool(c.nfe))


def success_vs_seconds(c):
    fig, ax = plt.subplots(figsize=(6, 4))
    if not c.seconds:
        _empty(ax, "results")
    for curve, color in zip(c.seconds, _colors(len(c.seconds))):
        yerr = np.vstack([curve.y - curve.lo, curve.hi - curve.y])
        if curve.kind == "learned":
            ax.plot(curve.x, curve.y, marker="o", ms=3, color=color, label=f"{curve.label} (learned)")
            ax.fill_between(curve.x, curve.lo, curve.hi, color=color, alpha=0.2, lw=0)
            for x, y, s in zip(curve.x, curve.y, curve.notes.get("steps", [])):
                ax.annotate(f"{s}", (x, y), textcoords="offset points", xytext=(2, -8), fontsize=6,
                            color=color)
        else:
            ax.errorbar(curve.x, curve.y, yerr=yerr, fmt="s", ms=5, capsize=3, color=color,
                        label=f"{curve.label} ({curve.kind})")
    if c.seconds and all(np.all(k.x > 0) for k in c.seconds):
        from matplotlib.ticker import FuncFormatter, NullFormatter
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))   # 0.001, not 10^-3
        ax.xaxis.set_minor_formatter(NullFormatter())                        # no "3x10^-1" between
    return _finish(fig, ax, "seconds per query (learned: K samples + dense check;\nlabels: steps)",
                   "success (%)", "success against wall-clock time", bool(c.seconds))


FIGURES = {"fig3a_success_vs_samples.png": success_vs_samples,
           "fig3b_free_vs_nfe.png": free_vs_nfe,
           "fig3c_success_vs_seconds.png": success_vs_seconds}
