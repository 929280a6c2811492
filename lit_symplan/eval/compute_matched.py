"""Compute-matched numbers of one evaluation: best-of-N, network evaluations, wall-clock.

What ``evaluate`` adds to metrics.json (``compute_matched_metrics``):

    best_of_n                {"n": [1..K], "percent": [...]} exact from the K samples (best_of_n.py)
    network_evals_per_step   network calls per integration step (frame averaging over k rolls: k)
    nfe_per_sample           steps x network_evals_per_step (learned rows only)
    check_seconds_per_query  wall time of the dense collision check of one query's K samples
                             (the protocol's own check, timed again on the stored samples;
                             recorded, never asserted on)

and, for ``evaluate --steps 1,2,4,8,...``, ``nfe_curve``: one entry per step count with its
free rate, best-of-K, seconds and the folder of its own results file (``steps/<n>``, or "." for
the run's main file), so that every point can be bootstrapped against every other.
"""
from __future__ import annotations

import time

import numpy as np

from ..constants import MAX_STEPS
from .best_of_n import best_of_n_record
from .metrics import score_paths
from .results import results_scene, results_space


def network_evals_per_step(planner) -> int:
    """Network calls per integration step: k for a frame-averaged field, else 1."""
    from ..frames import FrameAveraging
    frame = getattr(getattr(planner, "field", None), "frame", None)
    return int(frame.k) if isinstance(frame, FrameAveraging) else 1


def time_dense_check(d) -> float:
    """Seconds per query of the dense check (spacing 0.01) of all K samples, measured once on the
    stored samples (the kernel is already compiled by the evaluation itself)."""
    Q = np.shape(d["free"])[0]
    t0 = time.perf_counter()
    score_paths(d["samples"], d["query_env"], results_scene(d), space=results_space(d))
    return (time.perf_counter() - t0) / max(Q, 1)


def compute_matched_metrics(d, steps: int | None = None, evals_per_step: int | None = None) -> dict:
    """The compute-matched keys of one results mapping (learned rows carry the NFE)."""
    out = {"best_of_n": best_of_n_record(np.asarray(d["free"], bool)),
           "check_seconds_per_query": time_dense_check(d)}
    if steps is not None and evals_per_step is not None:
        out.update(network_evals_per_step=int(evals_per_step),
                   nfe_per_sample=int(steps) * int(evals_per_step))
    return out


def nfe_entry(metrics: dict, steps: int, folder: str) -> dict:
    """One point of ``nfe_curve`` from a run's metrics (summarize + compute_matched_metrics)."""
    return {"steps": int(steps), "nfe_per_sample": metrics.get("nfe_per_sample", int(steps)),
            "free": metrics["free"], "best_of_k": metrics["best_of_k"],
            "seconds_per_query": metrics["seconds_per_query"],
            "check_seconds_per_query": metrics.get("check_seconds_per_query"), "dir": folder}


def parse_steps(text) -> list[int]:
    """'8' or '1,2,4,8,16,32' -> [1, 2, 4, 8, 16, 32] (each >= 0 and listed once; 0 steps returns
    the prior itself, as ``Planner.sample`` allows)."""
    items = [t.strip() for t in str(text).split(",")]
    if not items or any(not t for t in items):
        raise ValueError(f"--steps takes an integer or a comma-separated list such as 1,2,4,8, got {text!r}")
    try:
        values = [int(t) for t in items]
    except ValueError:
        raise ValueError(f"--steps takes integers, got {text!r}") from None
    if any(v < 0 for v in values):
        raise ValueError(f"--steps must be >= 0 integration steps, got {text!r}")
    if any(v > MAX_STEPS for v in values):
        raise ValueError(f"--steps must be <= {MAX_STEPS} (MAX_STEPS in lit_symplan/constants.py), "
                         f"got {text!r}")
    if len(set(values)) != len(values):
        raise ValueError(f"--steps lists a step count twice: {text!r}")
    return values


PROTOCOL_STEPS = 8


def main_steps(values: list[int]) -> int:
    """Which step count a multi-step run stores as its main results file: the protocol's 8 when
    listed, else the first value."""
    return PROTOCOL_STEPS if PROTOCOL_STEPS in values else values[0]
