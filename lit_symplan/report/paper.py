"""The paper's published numbers, in one place, so every table prints ours beside theirs.

Values are percent free (or points) unless named otherwise; clearance in workspace units,
seconds per query. Source: "What Symmetry Buys a Learned Motion Planner", Tables floors,
two-by-two and replications, Sec. 4.2, 5.1-5.3 and the residual section.
"""
from __future__ import annotations

# Table floors: planner -> (free %, clearance, s/query). "<0.001" is stored as 0.001 with a flag.
FLOORS = {
    "straight": {"label": "straight line", "free": 15.6, "clearance": 0.055, "seconds": "<0.001"},
    "trajopt": {"label": "TrajOpt", "free": 74.0, "clearance": 0.026, "seconds": 0.352},
    "chomp": {"label": "CHOMP", "free": 88.8, "clearance": 0.019, "seconds": 0.394},
    "rrt_connect": {"label": "RRT-Connect", "free": 99.6, "clearance": 0.017, "seconds": 0.284},
    "expert": {"label": "expert (RRT+CHOMP)", "free": 100.0, "clearance": 0.037, "seconds": 0.342},
    "world": {"label": "flow, world frame", "free": 14.60, "clearance": -0.071, "seconds": 0.053},
    "reduced": {"label": "flow, (s,g) reduction", "free": 51.10, "clearance": -0.002, "seconds": 0.063},
}
CLASSICAL = ("straight", "trajopt", "chomp", "rrt_connect", "expert")   # no training behind them
FLOOR_ORDER = (*CLASSICAL, "world", "reduced")

# Untrained-prior floor and the reduced model's best-of-20 (Sec. 4.2).
PRIOR_BEST_OF_20 = 15.8
REDUCED_BEST_OF_20 = 87.2
WORLD_VS_STRAIGHT = {"diff": -1.02, "ci95": (-3.06, 0.90), "se": 1.01, "se_unpaired": 2.2}

# Every learned rate above and in the two-by-two is of a model trained to convergence on this
# many environments; a comparison of runs trained otherwise is not the paper's cell.
TRAIN_ENVS = 60

# Table two-by-two (60 envs, converged): row -> (global only, + local geometry).
TWO_BY_TWO = {
    "world": {"label": "world frame", "global": 14.60, "local": 54.54, "adds": 40.0,
              "cells": ("world", "world_local")},
    "reduced": {"label": "(s,g) reduction", "global": 51.10, "local": 79.37, "adds": 28.3,
                "cells": ("reduced", "reduced_local")},
    "reduced_so2": {"label": "+ equivariant backbone", "global": 51.27, "local": 82.13, "adds": 30.9,
                    "cells": ("reduced_so2", "reduced_so2_local")},
}

# Table replications: condition -> (world, reduced, gap as printed); "space" is the state space
# (``StateSpace.name``) whose runs fill the condition's rows.
REPLICATIONS = {
    "rigid": {"label": "SE(3) rigid body", "floor": 4.8, "space": "se3",
              "rows": {"20 ep.": (2.8, 6.2, 3.4), "155/159 ep.": (3.1, 10.0, 6.9)},
              "cells": ("rigid_world", "rigid_reduced")},
    "ddpm": {"label": "DDPM, matched network evaluations", "space": "r3",
             "rows": {"20 ep.": (12.27, 28.97, 16.71), "300 ep.": (13.51, 50.52, 37.01)},
             "cells": ("world_ddpm", "reduced_ddpm")},
}

# Scaling grid (Fig. 2a, 20 epochs): n training envs -> free %. Only the end points are given.
SCALING = {"world": {20: 12.9, 250: 15.4}, "reduced": {20: 19.2, 250: 45.5}}
SCALING_GAPS = (6.37, 20.87, 25.85, 30.08)
TRANSLATION_SPLIT = {"translations": 12.3, "rotations": 18.0}

# Teaser (Fig. 1): cell -> free % where the paper gives it, and the mechanism gains.
TEASER = {"world": 14.60, "query_conditioned": 15.59, "reduced": 51.10}
MECHANISMS = {"reduced_roll_aug": 0.8, "reduced_fa": 0.68, "reduced_so2": 0.15}
WORLD_SE3_AUG_MAX_GAIN = 2.1

# Sec. "Control: local geometry, and how it scales": the frame's value beside local geometry,
# reduced_local - world_local differenced within seed at a matched 80-epoch budget, two seeds at each
# scale: contrast -> {training envs: (points, +/- as printed)}.
LOCAL_GAP_BY_ENVS = {"reduced_local - world_local": {60: (22.37, 0.46), 250: (17.24, 0.17)}}
LOCAL_GAP_SEEDS, LOCAL_GAP_EPOCHS = 2, 80
# The paper's 250 is every environment below the held-out ones; ours stops at 240, since envs
# 240-249 validate (and 250-299 are held out): our count -> the paper's count it stands beside.
PAPER_ENVS_BESIDE = {240: 250}

# Clutter sweep (Sec. 5.3): obstacles -> reduced - world gap, points (16 is not given).
CLUTTER_GAP = {8: 29.4, 24: 41.2}

# The residual section.
# cell -> action -> r (K not stated); the reduced model's budget share is under 3e-4.
RESIDUAL = {"reduced": {"so2": 0.017, "se3": 0.0174}, "world": {"se3": 0.0881},
            "world_se3_aug": {"se3": 0.0181}}
BUDGET_SHARE_MAX = 3e-4
SCENE_CODE_STD = {"world": 0.0}

# The held-out free rate of every cell the paper reports one for (Table floors and the 2x2).
FREE_BY_CELL = {**{k: v["free"] for k, v in FLOORS.items()},
                **{r["cells"][0]: r["global"] for r in TWO_BY_TWO.values()},
                **{r["cells"][1]: r["local"] for r in TWO_BY_TWO.values()}}


def paper_difference(cell_a: str, cell_b: str):
    """The paper's free(A) - free(B) on its 500 held-out problems, or None where it reports no
    rate for one of the two cells. {"rate_a", "rate_b", "diff"}, plus "ci95" and "se" where the
    paper gives an interval (world against the straight line only)."""
    if cell_a not in FREE_BY_CELL or cell_b not in FREE_BY_CELL:
        return None
    ra, rb = FREE_BY_CELL[cell_a], FREE_BY_CELL[cell_b]
    out = {"rate_a": ra, "rate_b": rb, "diff": ra - rb}
    w = WORLD_VS_STRAIGHT
    if (cell_a, cell_b) == ("world", "straight"):
        out.update(diff=w["diff"], ci95=w["ci95"], se=w["se"])
    elif (cell_a, cell_b) == ("straight", "world"):
        out.update(diff=-w["diff"], ci95=(-w["ci95"][1], -w["ci95"][0]), se=w["se"])
    return out

