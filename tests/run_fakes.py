"""Stand-ins shared by the test folders: run directories written as a trained cell's evaluation
would write them, on the problems of a real run (table-placement tests of report and compare; no
model is trained), and straight-line 'expert' batches for one-step fits."""
import numpy as np
import torch


def fake_run(base, out, cell: str, free: float, *, kind: str = "learned", samples: int = 20, steps: int = 8,
             train_envs: int | None = 60, epochs: int = 20, seed: int = 0, config: dict | None = None,
             data_root: str | None = None, training: dict | None = None, protocol: dict | None = None,
             **extra) -> str:
    """An `evaluate --out` directory for ``cell`` on ``base``'s problems (a run directory written by
    evaluate), with ``free`` percent of its samples free and a consistent provenance (a training
    record with no checkpoint on disk, trained on ``data_root`` when given, with the fields of
    ``training`` added, and of ``protocol`` to its protocol), as a trained cell's evaluation would
    write it."""
    import hashlib
    import json
    from pathlib import Path

    from lit_symplan.data.manifest import sha256_file
    from lit_symplan.eval.metrics import summarize
    from lit_symplan.eval.provenance import env_span, is_full, problems_kind
    from lit_symplan.eval.results import load_results, save_results
    d = load_results(base)
    base_m = json.loads((Path(base) / "metrics.json").read_text())
    cfg = {**base_m["config"], **(config or {})}
    Q = d["free"].shape[0]
    K = samples if kind == "learned" else 1
    n = int(round(free / 100 * Q * K))
    paths, clr = free_and_colliding_paths(d, n, K)
    d.update(samples=paths, clearance=clr, free=clr >= 0, solved=np.ones((Q, K), bool),
             seconds=np.full(Q, 0.05), planner_name=cell, kind=kind)
    E = len(d["env_index"])
    problems = problems_kind(cfg)
    st = steps if kind == "learned" else None
    training = None if kind != "learned" else {
        "ckpt": f"/nonexistent/{cell}-s{seed}.ckpt",
        "ckpt_sha256": hashlib.sha256(f"{cell}-{seed}-{train_envs}-{epochs}{data_root or ''}".encode())
        .hexdigest(),
        "cell": cell,
        "train_envs": train_envs, "epochs": epochs, "steps": 100 * epochs, "seed": seed,
        "data_root": data_root, **(training or {})}
    d["provenance"] = {
        "schema": 1, "planner": {"name": cell, "kind": kind, "cell": cell,
                                 "state_space": str(np.asarray(d.get("state_space", "r3")))},
        "training": training,
        "protocol": {"problems": problems, "full": is_full(problems, Q, E, kind, K, st), "queries": Q,
                     "environments": E, "envs": env_span(d["env_index"]), "samples": K, "steps": st,
                     "pairs": cfg.get("pairs"),
                     "seed": 0, "clutter": cfg.get("clutter"), **(protocol or {})},
        "code": {"version": "test", "commit": None}}
    out = Path(out)
    out.mkdir(parents=True)
    save_results(out / "results.npz", d)
    m = {**summarize(d), "cell": cell, "config": {**cfg, "samples": K, "steps": st},
         "provenance": d["provenance"], **extra, "results_sha256": sha256_file(out / "results.npz")}
    (out / "metrics.json").write_text(json.dumps(m))
    return str(out)


def _clearance(d, paths):
    from lit_symplan.constants import ROBOT_RADIUS, SPACING
    from lit_symplan.eval.results import results_scene, results_space
    P = np.asarray(paths, np.float64)
    Q, K = P.shape[:2]
    env = np.repeat(np.asarray(d["query_env"]), K)
    return results_space(d).clearance(P.reshape(Q * K, *P.shape[2:]), env, results_scene(d),
                                      spacing=SPACING, rho=ROBOT_RADIUS)


def _legs(space, points, n):
    """A path of n waypoints through the given states (each (Q, D)), leg by leg along geodesics."""
    legs = len(points) - 1
    sizes = [n // legs + (1 if i < n % legs else 0) for i in range(legs)]
    out = []
    for i, (a, b) in enumerate(zip(points[:-1], points[1:])):
        m = sizes[i] + (1 if i else 0)
        seg = space.geodesic(torch.as_tensor(a), torch.as_tensor(b), m).numpy()
        out.append(seg if not i else seg[:, 1:])
    return np.concatenate(out, 1)


_CANDIDATES: dict = {}


def _digest(d) -> str:
    """A key for the problems of a results dict: the bytes of everything the candidate search reads
    (the queries, their environments, the scenes, the state space)."""
    import hashlib

    from lit_symplan.geometry.scene import SCENE_KEYS
    h = hashlib.sha256()
    for k in ("start", "goal", "query_env", "state_space", "sphere_count", "box_count", *SCENE_KEYS):
        a = np.asarray(d.get(k, "r3" if k == "state_space" else None))
        h.update(f"{k}:{a.dtype}:{a.shape}:".encode() + a.tobytes())
    return h.hexdigest()


def free_and_colliding_paths(d, n: int, K: int):
    """(Q, K, 64, D) paths between each query's endpoints, the first ``n`` samples (in query order)
    free under the dense check and the others colliding: a free path goes out of the cube along
    one of 26 directions, across outside it and back in to the goal (the first direction whose
    path is free), a colliding one through the centre of an obstacle of its scene. A query's
    candidates depend on its problem alone: they are searched once per base run (memoized), in
    query order and only as far as the ``n`` free samples need."""
    key = _digest(d)
    if key not in _CANDIDATES:
        _CANDIDATES[key] = _Candidates(d)
    c = _CANDIDATES[key]
    c.search_until(-(-n // K))
    paths = np.repeat(c.colliding[:, None], K, 1)
    clr = np.repeat(c.c_clr[:, None], K, 1)
    left = n
    for q in np.flatnonzero(c.has[:c.searched]):
        if left <= 0:
            break
        take = min(K, left)
        paths[q, :take], clr[q, :take] = c.free[q].astype(np.float32), c.f_clr[q]
        left -= take
    assert left <= 0, f"fake_run: only {n - left} of the {n} free samples asked for have a free path"
    return paths, clr


class _Candidates:
    """Per query of a base run: a colliding path and its clearance; the first free detour (NaN
    where none) and its clearance for the queries ``[:searched]``, searched in query order."""

    CHUNK = 16

    def __init__(self, d):
        import itertools

        from lit_symplan.eval.results import results_scene, results_space
        self.d, self.space, scene = d, results_space(d), results_scene(d)
        self.start, self.goal = (np.asarray(d[k], np.float64) for k in ("start", "goal"))
        Q, D = self.start.shape
        self.qe = np.asarray(d["query_env"])
        hit = np.stack([scene.sphere_centers[e][0] if scene.sphere_count[e] else scene.box_centers[e][0]
                        for e in self.qe])
        colliding = self._legs([self.start, self._at(self.start, hit), self.goal]).astype(np.float32)
        self.colliding, self.c_clr = colliding, _clearance(d, colliding[:, None])
        assert np.all(self.c_clr < 0), "fake_run: a path through an obstacle's centre is free"
        self.free = np.full((Q, colliding.shape[1], D), np.nan, np.float32)
        self.f_clr = np.full(Q, np.nan)
        self.has = np.zeros(Q, bool)
        self.searched = 0
        self.dirs = [np.array(v, float) for v in itertools.product((-1, 0, 1), repeat=3) if any(v)]
        self.dirs += list(np.random.default_rng(0).normal(size=(200, 3)))

    @staticmethod
    def _at(x, pos):
        y = x.copy()
        y[:, :3] = pos
        return y

    def _legs(self, points):
        from lit_symplan.constants import N_WAYPOINTS
        return _legs(self.space, points, N_WAYPOINTS)

    def search_until(self, want: int) -> None:
        """Search the next queries, a chunk at a time, until ``want`` of the searched have a free
        path or every query is searched."""
        Q = len(self.has)
        while self.searched < Q and self.has[:self.searched].sum() < want:
            chunk = np.arange(self.searched, min(Q, self.searched + self.CHUNK))
            self._search(chunk)
            self.searched = chunk[-1] + 1

    def _search(self, todo):
        """The first candidate (the straight line, then each direction in turn) free for each query
        of ``todo``: what a query gets does not depend on the others searched with it."""
        found = todo[:0]
        for u in [None] + self.dirs:
            if not len(todo):
                break
            s, g = self.start[todo], self.goal[todo]
            if u is None:
                cand = self._legs([s, g])
            else:
                far = 4 * u / np.linalg.norm(u)
                cand = self._legs([s, self._at(s, s[:, :3] + far), self._at(g, g[:, :3] + far), g])
            cand = cand.astype(np.float32)                # as stored: the clearance recheck derives
            ok = _clearance({**self.d, "query_env": self.qe[todo]}, cand[:, None]) >= 0
            self.free[todo[ok]] = cand[ok]
            found = np.concatenate([found, todo[ok]])
            todo = todo[~ok]
        if len(found):
            found.sort()
            self.has[found] = True
            self.f_clr[found] = _clearance({**self.d, "query_env": self.qe[found]}, self.free[found][:, None])


def straight_batches(n_batches=2, B=16):
    """Straight-line 'expert' batches in the DataModule's batch format (env 0)."""
    from lit_symplan.benchmark import make_scene, training_pairs
    from lit_symplan.geometry.scene import Scene
    scene = make_scene(0)
    s, g = training_pairs(0, B)
    tau = np.linspace(0, 1, 64)[None, :, None]
    batch = {"paths": torch.tensor(s[:, None] + tau * (g - s)[:, None], dtype=torch.float32),
             "start": torch.tensor(s, dtype=torch.float32), "goal": torch.tensor(g, dtype=torch.float32),
             "scene": Scene.stack([scene] * B).to_torch(dtype=torch.float32),
             "env_index": torch.zeros(B, dtype=torch.long)}
    return torch.utils.data.DataLoader([batch] * n_batches, batch_size=None, collate_fn=lambda b: b)
