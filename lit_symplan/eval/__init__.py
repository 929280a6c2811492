"""The paper's evaluation protocol: measuring (lit_symplan/report/ presents what it writes).

    protocol   problem_set, evaluate_sampler (learned / floors), evaluate_classical
    results    results.npz: build_results, save_results, load_results, validate_results, recheck
    metrics    free_rate, best_of_k, mean_clearance, summarize, score_paths (numba dense check)
    floors     GeodesicSampler, PriorSampler, compute_floors (the space's geodesic, best untrained prior)
    bootstrap  paired_bootstrap over environments, across_seeds, seed_matched
    residual   residual (r, Prop. 4 budget; SO(2) rolls / SE(3)), flow_states, planner_residuals
    scene_code scene_code_std (within-environment spread of the encoder's code)
    runs       run directories read back for the report (load_run, cell_stat)
    best_of_n / compute_matched / curves   exact best-of-N, NFE and seconds per query,
               the compute-matched curves with shared bootstrap bands
    orderings  the paper's claims as contrasts, judged on paired-bootstrap intervals
    show       plotly 3D views (stays here: the training callbacks draw them)
    callbacks  Lightning callbacks (imported on their own: they load lightning)
"""
from .bootstrap import across_seeds, paired_bootstrap, seed_matched
from .floors import GeodesicSampler, PriorSampler, compute_floors
from .metrics import best_of_k, free_rate, mean_clearance, score_paths, summarize
from .protocol import evaluate_classical, evaluate_sampler, problem_set
from .residual import flow_states, planner_residuals, residual
from .results import build_results, load_results, recheck, save_results, validate_results
from .scene_code import scene_code_std

__all__ = ["across_seeds", "paired_bootstrap", "seed_matched", "PriorSampler", "GeodesicSampler",
           "compute_floors", "best_of_k", "free_rate", "mean_clearance", "score_paths", "summarize",
           "evaluate_classical", "evaluate_sampler", "problem_set", "flow_states", "planner_residuals",
           "residual", "build_results", "load_results", "recheck", "save_results", "validate_results",
           "scene_code_std"]
