"""`results.npz`: one evaluation, plain numpy, enough to recheck every free flag from the file alone.

Keys, E environments, Q queries, K samples per query:

    robot_radius ()            rho used for the check
    spacing ()                 resampling spacing of the dense check
    env_index (E,)             environment of each stacked scene
    sphere_centers (E,S,3), sphere_radii (E,S), box_centers (E,B,3),
    box_half_extents (E,B,3), box_rotations (E,B,3,3)   padded (zero radius / zero extent)
    sphere_count (E,), box_count (E,)                    real entries per environment
    query_env (Q,)             index into the E axis (not an environment number)
    pair_index (Q,)            start-goal pair within its environment
    start (Q,D), goal (Q,D)    D = the state space's dim (3 for the point mass, 7 for poses)
    samples (Q,K,64,D)         world-frame trajectories (poses (x, y, z, qw, qx, qy, qz))
    state_space ()             the space's name ("r3", "se3"; a file without it is "r3"),
                               which gives the dense check (``StateSpace.clearance``: the robot
                               sphere, or the five-sphere body swept along the pose geodesics)
    free (Q,K) bool            whole resampled path has sdf >= rho, and solved
    clearance (Q,K)            min over the resampled path of sdf - rho (negative iff it collides;
                               for poses the min over the body's spheres)
    solved (Q,K) bool          the planner returned a path it claims is a solution; a classical
                               failure with no path stores the straight line in samples and
                               solved False, so free is False whatever the line's clearance
    seconds (Q,)               wall time per query (all K samples of it)
    planner_name (), kind ()   e.g. "rrt_connect" / "classical", "reduced" / "learned"
    device ()                  where it ran, in words
    provenance ()              JSON text: what produced the file (``eval.provenance``: the
                               planner and how it was trained, the protocol, the commit); a
                               file without it is refused by ``compare`` and ``report``

so free == solved & (clearance >= 0) holds exactly, which ``validate_results`` checks.
``check_benchmark`` trusts nothing else in the file: rho and the spacing must be the benchmark's
constants, every scene the one its ``env_index`` and obstacle counts (the clutter setting)
rebuild, and every query one of the space's benchmark problems; ``recheck``, ``compare`` and
``report`` run it (``load_benchmark_results``).
"""
from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from ..constants import HELDOUT_START, N_ENVS, N_WAYPOINTS, ROBOT_RADIUS, SPACING
from ..data.shards import atomic_write_bytes
from ..geometry.scene import SCENE_KEYS, Scene
from ..geometry.spaces import Euclidean3, StateSpace, space_named

REQUIRED_KEYS = ("robot_radius", "spacing", "env_index") + SCENE_KEYS + (
    "sphere_count", "box_count", "query_env", "start", "goal", "samples", "free", "clearance", "seconds")
OPTIONAL_KEYS = ("solved", "pair_index", "planner_name", "kind", "device", "provenance", "state_space")
DEFAULT_SPACE = "r3"          # files written before the key existed hold point-mass samples
KINDS = ("learned", "classical", "floor")


def build_results(scenes: list[Scene], env_index, query_env, start, goal, samples, clearance, seconds,
                  solved=None, pair_index=None, planner_name: str = "", kind: str = "learned",
                  device: str = "", robot_radius: float = ROBOT_RADIUS, spacing: float = SPACING,
                  provenance: dict | None = None, space: StateSpace = Euclidean3()) -> dict:
    """Assemble (and validate) a results dict; free is derived, never passed in.

    start, goal (Q, D), samples (Q, K, 64, D), clearance (Q, K) with D = ``space.dim``."""
    stacked = Scene.stack([s.to_numpy() for s in scenes])
    clearance = np.asarray(clearance, np.float64)
    solved = np.ones(clearance.shape, bool) if solved is None else np.asarray(solved, bool)
    Q = clearance.shape[0]
    d = {"robot_radius": np.float64(robot_radius), "spacing": np.float64(spacing),
         "env_index": np.asarray(env_index, np.int64),
         **{k: np.asarray(getattr(stacked, k), np.float64) for k in SCENE_KEYS},
         "sphere_count": np.asarray(stacked.sphere_count, np.int64),
         "box_count": np.asarray(stacked.box_count, np.int64),
         "query_env": np.asarray(query_env, np.int64),
         "pair_index": np.arange(Q, dtype=np.int64) if pair_index is None else np.asarray(pair_index,
                                                                                          np.int64),
         "start": np.asarray(start, np.float64), "goal": np.asarray(goal, np.float64),
         "samples": np.asarray(samples,
                               np.float32 if np.asarray(samples).dtype == np.float32 else np.float64),
         "clearance": clearance, "solved": solved, "free": solved & (clearance >= 0),
         "seconds": np.asarray(seconds, np.float64),
         "planner_name": np.array(str(planner_name)), "kind": np.array(str(kind)),
         "device": np.array(str(device)), "state_space": np.array(space.name)}
    if provenance is not None:
        d["provenance"] = np.array(json.dumps(provenance, sort_keys=True))
    validate_results(d)
    return d


def _shape_error(name: str, key: str, got, want: str) -> ValueError:
    return ValueError(f"{name}: {key!r} has shape {tuple(got)}, expected {want}")


def validate_results(d, name: str = "results") -> None:
    """Raise ValueError naming the key if d is not a well-formed results mapping."""
    files = set(d.files) if hasattr(d, "files") else set(d)
    missing = [k for k in REQUIRED_KEYS if k not in files]
    if missing:
        raise ValueError(f"{name} is missing keys {missing}")
    E = np.shape(d["env_index"])
    if len(E) != 1:
        raise _shape_error(name, "env_index", E, "(E,)")
    E = E[0]
    S = np.shape(d["sphere_radii"])[-1] if np.ndim(d["sphere_radii"]) == 2 else None
    B = np.shape(d["box_half_extents"])[1] if np.ndim(d["box_half_extents"]) == 3 else None
    want = {"sphere_centers": (E, S, 3), "sphere_radii": (E, S), "box_centers": (E, B, 3),
            "box_half_extents": (E, B, 3), "box_rotations": (E, B, 3, 3),
            "sphere_count": (E,), "box_count": (E,)}
    for k, shp in want.items():
        if None in shp or np.shape(d[k]) != shp:
            raise _shape_error(name, k, np.shape(d[k]), str(tuple("?" if s is None else s for s in shp)))
    try:
        D = results_space(d).dim
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None
    samples = np.shape(d["samples"])
    if len(samples) != 4 or samples[2:] != (N_WAYPOINTS, D):
        raise _shape_error(name, "samples", samples, f"(Q, K, {N_WAYPOINTS}, {D})")
    Q, K = samples[:2]
    per_query = {"query_env": (Q,), "start": (Q, D), "goal": (Q, D), "free": (Q, K),
                 "clearance": (Q, K), "seconds": (Q,)}
    if "solved" in files:
        per_query["solved"] = (Q, K)
    if "pair_index" in files:
        per_query["pair_index"] = (Q,)
    for k, shp in per_query.items():
        if np.shape(d[k]) != shp:
            raise _shape_error(name, k, np.shape(d[k]), str(shp))
    qe = np.asarray(d["query_env"])
    if Q and (qe.min() < 0 or qe.max() >= E):
        raise ValueError(f"{name}: 'query_env' must index the {E} environments, got range "
                         f"[{qe.min()}, {qe.max()}]")
    for k in ("samples", "start", "goal", "clearance", "seconds"):
        if not np.all(np.isfinite(d[k])):
            raise ValueError(f"{name}: {k!r} holds NaN or inf")
    _check_on_manifold(d, name)
    free = np.asarray(d["free"])
    if free.dtype != bool:
        raise ValueError(f"{name}: 'free' must be bool, got {free.dtype}")
    solved = np.asarray(d["solved"], bool) if "solved" in files else np.ones((Q, K), bool)
    implied = solved & (np.asarray(d["clearance"]) >= 0)
    if np.any(free != implied):
        n = int(np.sum(free != implied))
        raise ValueError(f"{name}: 'free' disagrees with solved & (clearance >= 0) on {n} samples")
    counts_ok = ((np.asarray(d["sphere_count"]) <= (S or 0)).all()
                 and (np.asarray(d["box_count"]) <= (B or 0)).all())
    if not counts_ok:
        raise ValueError(f"{name}: sphere_count/box_count exceed the padded sizes S={S}, B={B}")
    if "kind" in files and str(d["kind"]) not in KINDS:
        raise ValueError(f"{name}: 'kind' must be one of {KINDS}, got {str(d['kind'])!r}")


MANIFOLD_ATOL = 1e-4     # float32 samples: a unit quaternion stored in single precision is within 1e-6


def _check_on_manifold(d, name: str) -> None:
    """Every stored state lies on its space's manifold (``StateSpace.projx`` leaves it where it is:
    a pose's quaternion has unit norm); a sample scaled off it is refused, not measured."""
    import torch
    space = results_space(d)
    for k in ("start", "goal", "samples"):
        x = torch.as_tensor(np.asarray(d[k], np.float64))
        if not x.numel():
            continue
        err = float(torch.max(torch.abs(space.projx(x) - x)))
        if not err <= MANIFOLD_ATOL:
            raise ValueError(f"{name}: {k!r} holds states off the {space.name} manifold (up to {err:.3g} "
                             f"from it, e.g. a quaternion that is not unit norm)")


def save_results(path, d: dict) -> Path:
    """Validate then write atomically (temp file + rename). Returns the path."""
    validate_results(d, name=str(path))
    path = Path(path)
    d = dict(d)
    prov = d.pop("provenance", None)
    if prov is not None:
        d["provenance"] = np.array(json.dumps(prov, sort_keys=True) if isinstance(prov, dict) else str(prov))
    atomic_write_bytes(path, lambda f: np.savez_compressed(f, **{k: np.asarray(v) for k, v in d.items()}))
    return path


def load_results(path) -> dict:
    """Load and validate results.npz (a directory means DIR/results.npz)."""
    path = Path(path)
    if path.is_dir():
        path = path / "results.npz"
    if not path.exists():
        raise FileNotFoundError(f"results file {path} does not exist")
    try:
        with np.load(path, allow_pickle=False) as z:
            d = {k: z[k] for k in z.files}
    except (zipfile.BadZipFile, OSError, EOFError, ValueError) as exc:
        raise ValueError(f"results file {path} is corrupt or truncated ({type(exc).__name__}: "
                         f"{exc})") from None
    validate_results(d, name=str(path))
    d.setdefault("solved", np.ones(d["free"].shape, bool))
    d.setdefault("pair_index", np.arange(d["free"].shape[0]))
    for k in ("planner_name", "kind", "device"):
        d[k] = str(d[k]) if k in d else ""
    d["state_space"] = results_space(d).name
    d["provenance"] = parse_provenance(d.get("provenance"), name=str(path))
    return d


def parse_provenance(raw, name: str = "results") -> dict | None:
    """The ``provenance`` entry as a dict (None when the file has none); ValueError if malformed."""
    if raw is None:
        return None
    if isinstance(raw, dict):
        return raw
    try:
        p = json.loads(str(np.asarray(raw)))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{name}: 'provenance' is not valid JSON ({exc})") from None
    if not isinstance(p, dict):
        raise ValueError(f"{name}: 'provenance' must be a JSON object, got {type(p).__name__}")
    return p


SCENE_ATOL = 1e-9


def check_benchmark(d, name: str = "results") -> None:
    """ValueError unless rho and spacing are the benchmark's and each stored scene is the one
    the file's state space rebuilds for its env_index and obstacle counts (the clutter setting):
    ``benchmark.streams.scene_for`` on the space's ``layout`` of the counts (the PointMass3D
    scenes of the point mass and the body, the arm's tabletop)."""
    from ..benchmark.streams import problems_of, scene_for
    space = results_space(d)
    for key, want in (("robot_radius", ROBOT_RADIUS), ("spacing", SPACING)):
        got = float(np.asarray(d[key]))
        if not abs(got - want) <= 1e-12:
            raise ValueError(f"{name}: {key} {got:g} is not the benchmark's {want:g}")
    envs = np.asarray(d["env_index"])
    bad = [int(e) for e in envs if not 0 <= e < N_ENVS]
    if bad:
        raise ValueError(f"{name}: env_index {bad[0]} is outside 0..{N_ENVS - 1}")
    if len(set(envs.tolist())) != len(envs):
        raise ValueError(f"{name}: env_index lists an environment twice")
    stored = results_scene(d)
    counts = {"sphere_centers": "sphere_count", "sphere_radii": "sphere_count", "box_centers": "box_count",
              "box_half_extents": "box_count", "box_rotations": "box_count"}
    for i, e in enumerate(envs.tolist()):
        ns, nb = int(stored.sphere_count[i]), int(stored.box_count[i])
        ref = scene_for(space, int(e), **problems_of(space).layout(ns, nb))
        for k in SCENE_KEYS:
            n = ns if counts[k] == "sphere_count" else nb
            got, want = np.asarray(getattr(stored, k)[i][:n], np.float64), np.asarray(getattr(ref, k),
                                                                                      np.float64)
            if got.shape != want.shape or not np.all(np.abs(got - want) <= SCENE_ATOL):
                err = float(np.max(np.abs(got - want))) if got.shape == want.shape else float("nan")
                raise ValueError(f"{name}: the scene stored for environment {e} is not the benchmark's "
                                 f"({k} differs by up to {err:.3g})")
    _check_queries(d, name, stored)


def _check_queries(d, name: str, stored: Scene) -> None:
    """Each query is pair ``pair_index`` of its environment's held-out stream (or, on the generated
    layouts, of its training pairs, ``evaluate --training-pairs``) for that environment's layout,
    as the file's state space draws them (``benchmark.streams.problem_pairs``)."""
    from ..benchmark.streams import problem_pairs
    space = results_space(d)
    qe, pi = np.asarray(d["query_env"]), np.asarray(d["pair_index"])
    ends = np.concatenate([np.asarray(d["start"]), np.asarray(d["goal"])], axis=1)
    for i, e in enumerate(np.asarray(d["env_index"]).tolist()):
        qs = np.flatnonzero(qe == i)
        if not len(qs):
            continue
        if pi[qs].min() < 0:
            raise ValueError(f"{name}: a negative pair_index in environment {e}")
        counts = (int(stored.sphere_count[i]), int(stored.box_count[i]))
        for stream in ("heldout", "training"):
            ref = problem_pairs(space, int(e), int(pi[qs].max()) + 1, stream, *counts)
            if ref is not None and np.all(np.abs(ends[qs] - ref[pi[qs]]) <= SCENE_ATOL):
                break
        else:
            raise ValueError(f"{name}: the queries stored for environment {e} are not its benchmark "
                             f"start-goal pairs")


ENDPOINT_ATOL = 1e-4     # float32 samples of coordinates within the unit cube


def check_query_set(d, name: str = "results") -> None:
    """The queries are a whole protocol, each once: no (environment, pair) twice; every environment
    holds pairs 0..P-1 for one P (``evaluate --pairs P`` of each environment, as ``eval.protocol``
    draws them), the P its provenance states when it has one; and every sample joins its own query's
    start to its goal (a path copied from another query does not). ValueError naming the first
    breach (a cherry-picked file: one query copied over the others, or some queries dropped)."""
    qe, pi = np.asarray(d["query_env"]), np.asarray(d["pair_index"])
    E = len(np.asarray(d["env_index"]))
    keys = qe.astype(np.int64) * (int(pi.max(initial=0)) + 1) + pi
    if len(np.unique(keys)) != len(keys):
        raise ValueError(f"{name}: a query (environment, pair) is stored more than once")
    counts = np.bincount(qe, minlength=E)
    pairs = int(counts.max(initial=0))
    prov = d.get("provenance") if hasattr(d, "get") else None
    stated = ((prov or {}).get("protocol") or {}).get("pairs") if isinstance(prov, dict) else None
    for i, e in enumerate(np.asarray(d["env_index"]).tolist()):
        got = np.sort(pi[qe == i])
        if len(got) != pairs or not np.array_equal(got, np.arange(pairs)):
            raise ValueError(f"{name}: environment {e} holds pairs {_span(got)}, not 0-{pairs - 1} as the "
                             f"others: the file is not a whole evaluation (queries dropped or copied)")
    if stated is not None and pairs != int(stated):
        raise ValueError(f"{name}: {pairs} pairs per environment stored, its provenance states {stated}")
    _check_endpoints(d, name)


def _span(ids) -> str:
    ids = [int(i) for i in ids]
    return ",".join(map(str, ids[:6])) + ("..." if len(ids) > 6 else "") if ids else "none"


def _check_endpoints(d, name: str) -> None:
    """Each sample starts at its query's start and ends at its goal (a pose's quaternion up to sign)."""
    samples = np.asarray(d["samples"], np.float64)
    if not samples.size:
        return
    for k, idx in (("start", 0), ("goal", -1)):
        want = np.asarray(d[k], np.float64)[:, None]
        got = samples[:, :, idx]
        err = np.abs(got - want)
        if results_space(d).name == "se3":               # q and -q are one rotation
            err[..., 3:] = np.minimum(err[..., 3:], np.abs(got[..., 3:] + want[..., 3:]))
        bad = np.argwhere(err.max(-1) > ENDPOINT_ATOL)
        if len(bad):
            q, j = (int(v) for v in bad[0])
            raise ValueError(f"{name}: sample {j} of query {q} does not {k} at its query's {k} "
                             f"({len(bad)} samples so): its path belongs to another query")


def load_benchmark_results(path) -> dict:
    """load_results, then check_benchmark: a file that claims other constants or scenes is refused."""
    d = load_results(path)
    check_benchmark(d, name=str(path))
    return d


def results_space(d) -> StateSpace:
    """The state space a results mapping's samples live in (``state_space``; "r3" when absent)."""
    return space_named(str(np.asarray(d.get("state_space", DEFAULT_SPACE))))


def positions(x, d) -> np.ndarray:
    """The positions (..., 3) of states x (..., D) of results mapping d (a pose's reference point)."""
    return np.asarray(results_space(d).position(np.asarray(x, np.float64)))


def path_coordinates(x, d) -> np.ndarray:
    """What length and roughness of states x (..., D) of results mapping d are measured on
    (``StateSpace.path_coordinates``: the positions; the arm's joint angles)."""
    return np.asarray(results_space(d).path_coordinates(np.asarray(x, np.float64)))


def on_heldout_protocol(d) -> bool:
    """Whether a (checked) results mapping holds problems of the paper's held-out protocol in
    its own state space: held-out environments only, at the paper's clutter; the problems the
    paper's figures are measured on. Re-derived from the file's own scenes, for callers that
    hold only a results.npz; ``eval.runs.on_heldout_problems`` answers the same from a
    metrics.json's config (two files of different spaces are never one comparison:
    ``cli.compare`` refuses them)."""
    from ..benchmark.streams import problems_of
    envs = np.asarray(d["env_index"])
    layout = problems_of(results_space(d)).layout      # {} for the space's own (the paper's) layout
    clutter = all(not layout(int(ns), int(nb)) for ns, nb in zip(d["sphere_count"], d["box_count"]))
    return bool(len(envs) and np.all(envs >= HELDOUT_START) and clutter)


def results_scene(d) -> Scene:
    """The stacked (E, ...) numpy scene of a results mapping, with counts."""
    return Scene(*(np.asarray(d[k], np.float64) for k in SCENE_KEYS),
                 sphere_count=np.asarray(d["sphere_count"]), box_count=np.asarray(d["box_count"]))


UNSOLVED_ATOL = 1e-9


def unsolved_mismatch(d, samples, solved, clearance=None) -> int:
    """Samples whose ``solved`` flag the file cannot back: a learned planner returns every sample
    (all solved); a classical failure stores either the straight line (no usable path) or the
    planner's own failed attempt, which is in collision (CHOMP still colliding after its
    iterations). So an unsolved classical sample that is neither the straight line between its
    query's endpoints nor in collision (``clearance``, re-derived, < 0) was marked unsolved after
    the fact; without ``clearance`` every unsolved sample off the line counts."""
    if str(np.asarray(d.get("kind", "learned"))) != "classical":      # learned samples and floors
        return int(np.sum(~solved))
    import torch
    space = results_space(d)
    start, goal = (torch.as_tensor(np.asarray(d[k], np.float64)) for k in ("start", "goal"))
    line = space.geodesic(start, goal, samples.shape[2]).numpy()             # (Q, 64, dim): the floor
    is_line = np.all(np.abs(samples - line[:, None]) <= UNSOLVED_ATOL, axis=(-1, -2))   # (Q, K)
    colliding = np.zeros_like(is_line) if clearance is None else np.asarray(clearance) < 0
    return int(np.sum(~solved & ~is_line & ~colliding))


def recheck(d, tol: float = 1e-6, name: str = "results") -> dict:
    """Recompute clearance and free with the benchmark's rho and spacing on the scenes rebuilt from
    env_index (``check_benchmark`` and ``check_query_set`` first: a file whose constants, scenes or
    query set differ is refused). The one consistency check of a results file: ``evaluate
    --recheck``, ``compare`` and ``report`` all run it (``require_consistent``).

    Returns {"samples", "free_mismatch", "solved_mismatch", "max_clearance_error", "ok"}; ``ok``
    is True when every stored free flag is reproduced, every unsolved flag is backed by the file
    (``unsolved_mismatch``) and clearance agrees to ``tol``.
    """
    space = results_space(d)
    Q, K = d["free"].shape
    paths = np.asarray(d["samples"], np.float64).reshape(Q * K, N_WAYPOINTS, space.dim)
    env = np.repeat(np.asarray(d["query_env"]), K)
    check_benchmark(d, name)
    check_query_set(d, name)
    clr = space.clearance(paths, env, results_scene(d), spacing=SPACING, rho=ROBOT_RADIUS).reshape(Q, K)
    solved = np.asarray(d.get("solved", np.ones((Q, K), bool)), bool)
    free = solved & (clr >= 0)
    mism = int(np.sum(free != np.asarray(d["free"])))
    bad_solved = unsolved_mismatch(d, paths.reshape(Q, K, N_WAYPOINTS, space.dim), solved, clr)
    err = float(np.max(np.abs(clr - d["clearance"]))) if clr.size else 0.0
    return {"samples": int(Q * K), "free_mismatch": mism, "solved_mismatch": bad_solved,
            "max_clearance_error": err, "ok": bool(mism == 0 and bad_solved == 0 and err <= tol)}


def require_consistent(d, name: str = "results") -> dict:
    """``recheck`` of a loaded results mapping; ValueError in one line unless it is ``ok`` (what
    ``compare`` and ``report`` run on every input, as ``evaluate --recheck`` does)."""
    rep = recheck(d, name=name)
    if not rep["ok"]:
        raise ValueError(f"{name}: fails --recheck ({recheck_summary(rep)}): its flags or clearances are "
                         f"not what its samples give")
    return rep


def recheck_summary(rep: dict) -> str:
    return (f"{rep['samples']} samples, {rep['free_mismatch']} free flags differ, {rep['solved_mismatch']} "
            f"unsolved flags the file cannot back, max |clearance error| {rep['max_clearance_error']:.2e}")
