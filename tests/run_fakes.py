"""Stand-ins shared by the test folders: run directories written as a trained cell's evaluation
would write them, on the problems of a real run (table-placement tests of report and compare; no
model is trained), and straight-line 'expert' batches for one-step fits."""
import numpy as np
import torch


def fake_run(base, out, cell: str, free: float, *, kind: str = "learned", samples: int = 20, steps: int = 8,
             train_envs: int | None = 60, epochs: int = 20, seed: int = 0, config: dict | None = None,
             **extra) -> str:
    """An `evaluate --out` directory for ``cell`` on ``base``'s problems (a run directory written by
    evaluate), with ``free`` percent of its samples free and a consistent provenance (a training
    record with no checkpoint on disk), as a trained cell's evaluation would write it."""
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
    d["samples"] = np.repeat(d["samples"][:, :1], K, 1).astype(np.float32)
    n = int(round(free / 100 * Q * K))
    clr = np.full(Q * K, -0.01)
    clr[:n] = 0.01
    d.update(clearance=clr.reshape(Q, K), solved=np.ones((Q, K), bool), free=clr.reshape(Q, K) >= 0,
             seconds=np.full(Q, 0.05), planner_name=cell, kind=kind)
    E = len(d["env_index"])
    problems = problems_kind(cfg)
    st = steps if kind == "learned" else None
    training = None if kind != "learned" else {
        "ckpt": f"/nonexistent/{cell}-s{seed}.ckpt", "ckpt_sha256": "0" * 64, "cell": cell,
        "train_envs": train_envs, "epochs": epochs, "steps": 100 * epochs, "seed": seed}
    d["provenance"] = {
        "schema": 1, "planner": {"name": cell, "kind": kind, "cell": cell,
                                 "state_space": str(np.asarray(d.get("state_space", "r3")))},
        "training": training,
        "protocol": {"problems": problems, "full": is_full(problems, Q, E, kind, K, st), "queries": Q,
                     "environments": E, "envs": env_span(d["env_index"]), "samples": K, "steps": st,
                     "seed": 0, "clutter": cfg.get("clutter")},
        "code": {"version": "test", "commit": None}}
    out = Path(out)
    out.mkdir(parents=True)
    save_results(out / "results.npz", d)
    m = {**summarize(d), "cell": cell, "config": {**cfg, "samples": K, "steps": st},
         "provenance": d["provenance"], **extra, "results_sha256": sha256_file(out / "results.npz")}
    (out / "metrics.json").write_text(json.dumps(m))
    return str(out)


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
