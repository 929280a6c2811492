"""Expert dataset generation for every state space: per-environment shards, resumable, on
processes or Ray.

    generate(cfg, out) -> GenerationSummary

Shard ``env_XXXX.npz`` (plain numpy; written by ``shards.save_shard``) holds the scene keys,
``env_index ()`` and, for R rows (R = 2 x kept pairs with reversals, else kept pairs) and
M = ``runs_per_pair`` paths per row::

    start (R, 3), goal (R, 3)          every path of row r runs start[r] -> goal[r]
    paths (R, M, 64, 3)                world-frame waypoints (positions), float64
    (pose shards, ``space: se3``: also start_pose, goal_pose, paths_pose ... 7; arm shards,
    ``space: panda``: start, goal, paths hold the 7 joint angles; see expert_data)
    n_valid (R,)                       paths[r, :n_valid[r]] are distinct runs; later entries
                                       repeat them cyclically (failed runs are padding)
    pair_index (R,)                    which training pair (``training_pairs(env, P)[k]``)
    reversed (R,)                      row 2k is pair k forward; row 2k+1 is it time-reversed,
                                       stored as the pair (g, s): "30 paths per pair including
                                       time reversals" = 15 runs forward + the same 15 reversed
    dropped_pairs (D,)                 pairs with < min_valid_runs valid runs (counted, not kept)
    config_hash (), stats () (JSON)    provenance and the env's deterministic counts

Resumption: work is split into (env, chunk-of-pairs) tasks. A finished chunk is a file under
``DIR/.partial/``; once all chunks of an env exist they are joined into the shard (atomic
rename) and the partial files removed. A rerun skips an env only when its shard is the file
the manifest recorded (same sha256), reuses a finished chunk only when the manifest recorded
its sha256 (``manifest["chunks"]``, written as each chunk comes back), and redoes the rest:
killing the run at any moment loses at most the chunks in flight, and the result is
byte-identical to an uninterrupted run (per-pair seeding, deterministic zip). A shard the manifest does not
vouch for (no manifest, or no entry: a kill between the shard's rename and the manifest
write, or a deleted manifest) is never taken on its own word: the env is generated again from
the config and seed, and the shard is kept only if it is byte-identical to that; otherwise the
run stops with an error naming the file. A shard that does not load, that belongs to another
config, or that differs from its manifest entry stops the run before any work, likewise.

The whole run holds ``lock.output_lock(out)``: a second run on one directory is refused in
one line naming the first, before it writes anything.
"""
from __future__ import annotations

import json
import shutil
import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .backends import execute
from .config import GenerateConfig, build_planner
from .expert_runs import CHUNK_KEYS, chunk_path, env_scene, load_chunk, partial_dir
from .lock import output_lock
from .manifest import new_manifest, read_manifest, sha256_file, write_manifest
from .shards import load_shard, save_shard, shard_name

GENERATED_KEYS = ("n_valid", "pair_index", "reversed", "dropped_pairs", "config_hash", "stats")


@dataclass
class GenerationSummary:
    out: Path
    manifest: dict
    envs_generated: list[int] = field(default_factory=list)
    envs_skipped: list[int] = field(default_factory=list)
    wall_seconds: float = 0.0
    runs_this_call: int = 0

    def table(self) -> str:
        """Per-split summary: envs done, rows, paths, failures, throughput."""
        man = self.manifest
        head = f"{'split':<10}{'envs':>10}{'rows':>9}{'paths':>10}{'runs':>9}{'failed':>8}{'dropped':>9}"
        lines = [head, "-" * len(head)]
        for name, envs in man["splits"].items():
            es = [man["envs"][str(e)] for e in envs if str(e) in man["envs"]]
            tot = {k: sum(x[k] for x in es) for k in ("rows", "paths_stored", "runs", "runs_failed",
                                                      "pairs_dropped")}
            lines.append(f"{name:<10}{f'{len(es)}/{len(envs)}':>10}{tot['rows']:>9}{tot['paths_stored']:>10}"
                         f"{tot['runs']:>9}{tot['runs_failed']:>8}{tot['pairs_dropped']:>9}")
        fails: Counter = Counter()
        for x in man["envs"].values():
            fails.update(x["failures"])
        rate = self.runs_this_call / self.wall_seconds if self.wall_seconds > 0 else float("nan")
        lines.append(f"failures by reason: {dict(fails) or 'none'}")
        lines.append(f"this run: {len(self.envs_generated)} envs generated, {len(self.envs_skipped)} already "
                     "done, "
                     f"{self.runs_this_call} runs in {self.wall_seconds:.1f} s ({rate:.1f} runs/s)")
        lines.append(f"dataset {'complete' if man['complete'] else 'INCOMPLETE'}: {self.out}")
        return "\n".join(lines)


def _existing_shard(path: Path, config_hash: str) -> bool:
    """True if a finished shard of this config exists; raises ValueError if it is bad or foreign."""
    if not path.exists():
        return False
    d = load_shard(path)          # ValueError naming the file when corrupt or truncated
    missing = [k for k in GENERATED_KEYS if k not in d]
    if missing:
        raise ValueError(f"shard {path} lacks the generator's keys {missing}: not written by this "
                         f"generator, or damaged; delete it to regenerate")
    found = str(d.get("config_hash", ""))
    if found != config_hash:
        raise ValueError(f"shard {path} was generated with another config (hash {found or 'none'}, "
                         f"this config {config_hash}); use another --out or delete it")
    return True


def _entry_from_shard(cfg: GenerateConfig, path: Path, d: dict | None = None, seconds=None) -> dict:
    d = load_shard(path) if d is None else d
    st = json.loads(str(d["stats"]))
    return {"split": cfg.split_of[int(d["env_index"])], "shard": path.name, "sha256": sha256_file(path),
            "rows": int(d["start"].shape[0]), "paths_stored": int(d["paths"].shape[0] * d["paths"].shape[1]),
            "paths_valid": int(np.asarray(d["n_valid"]).sum()),
            "pairs_kept": st["pairs"] - len(st["dropped_pairs"]), "pairs_dropped": len(st["dropped_pairs"]),
            "runs": st["runs"], "runs_ok": st["runs_ok"], "runs_failed": st["runs"] - st["runs_ok"],
            "failures": st["failures"], "seconds": seconds}


def assemble_shard(cfg: GenerateConfig, out: Path, env: int, path: Path | None = None) -> dict:
    """Join an env's chunk files into its shard (atomic; at ``path``, default ``out/env_XXXX.npz``),
    return its manifest entry. The partial files are removed only when the shard is the real one."""
    h = cfg.config_hash()
    parts = [load_chunk(chunk_path(out, env, c), h, cfg.chunk_range(c)) for c in range(cfg.n_chunks)]
    missing = [c for c, p in enumerate(parts) if p is None]
    assert not missing, f"env {env}: chunks {missing} are not finished"
    arrays = {k: np.concatenate([p[0][k] for p in parts]) for k in CHUNK_KEYS}
    fails: Counter = Counter()
    for _, st in parts:
        fails.update(st["failures"])
    dropped = [p for _, st in parts for p in st["dropped_pairs"]]
    stats = {"pairs": cfg.pairs_per_env, "runs": sum(st["runs"] for _, st in parts),
             "runs_ok": sum(st["runs_ok"] for _, st in parts), "failures": dict(sorted(fails.items())),
             "dropped_pairs": dropped}
    states = cfg.expert_data.shard_arrays(arrays.pop("start"), arrays.pop("goal"), arrays.pop("paths"))
    final = path is None
    path = out / shard_name(env) if final else path
    save_shard(path, env_scene(cfg, env), states.pop("start"), states.pop("goal"), states.pop("paths"), env,
               **states, **arrays, dropped_pairs=np.asarray(dropped, np.int64), config_hash=np.asarray(h),
               stats=np.asarray(json.dumps(stats, sort_keys=True)))
    if final:
        shutil.rmtree(partial_dir(out, env), ignore_errors=True)
    return _entry_from_shard(cfg, path, seconds=sum(st["seconds"] for _, st in parts))


def confirm_shard(cfg: GenerateConfig, out: Path, env: int) -> dict:
    """An existing shard the manifest does not vouch for, against the env regenerated from the
    config and seed (its chunks are finished): the manifest entry when byte-identical, else a
    ValueError naming the file. The regenerated chunks are kept either way until it is settled,
    so after the user deletes a refused shard the rerun only joins them."""
    path = out / shard_name(env)
    fresh = partial_dir(out, env) / "regenerated.npz"
    entry = assemble_shard(cfg, out, env, path=fresh)
    found = sha256_file(path)
    fresh.unlink()
    if found != entry["sha256"]:
        raise ValueError(f"shard {path} is not what this config and seed generate (sha256 {found[:12]}..., "
                         f"regenerated {entry['sha256'][:12]}...): it was changed after it was written; "
                         f"delete it and rerun to replace it")
    shutil.rmtree(partial_dir(out, env), ignore_errors=True)
    return entry | {"shard": path.name}


def generate(cfg: GenerateConfig, out=None, workers: int | None = None, backend: str | None = None,
             ray_address: str | None = None, progress: bool = True) -> GenerationSummary:
    """Generate (or resume) the dataset of cfg under out (default cfg.out); see module docstring."""
    cfg = cfg.override(out=str(out) if out is not None else None, workers=workers, backend=backend,
                       ray_address=ray_address)
    if cfg.out is None:
        raise ValueError("no output directory: give --out DIR or set 'out' in the config")
    build_planner(cfg.planner)                       # unknown planner / bad init_args: fail now
    if cfg.backend == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise ValueError("--backend ray needs Ray: pip install 'lit_symplan[ray]'") from None
    with output_lock(cfg.out, "generate"):
        return _generate(cfg, Path(cfg.out), progress)


def _plan_work(cfg: GenerateConfig, out: Path, man: dict, summary: GenerationSummary):
    """Everything that can fail on existing files fails here, before any planning.

    -> (todo {env: chunks to run}, suspect [envs whose existing shard must be regenerated and
    compared]); skipped envs go to ``summary.envs_skipped``. A chunk file counts as finished
    only when it loads for this config and its sha256 is the one ``man["chunks"]`` recorded.
    """
    h = cfg.config_hash()
    recorded_chunks, man["chunks"] = man.get("chunks", {}), {}

    def finished(env: int, c: int) -> bool:
        path, key = chunk_path(out, env, c), chunk_key(env, c)
        if key not in recorded_chunks or load_chunk(path, h, cfg.chunk_range(c)) is None:
            return False
        if sha256_file(path) != recorded_chunks[key]:
            return False                 # changed after its worker wrote it: redo it
        man["chunks"][key] = recorded_chunks[key]
        return True

    todo: dict[int, list[int]] = {}
    suspect: list[int] = []
    for env in cfg.envs:
        path = out / shard_name(env)
        recorded = man["envs"].pop(str(env), None)
        if _existing_shard(path, h):
            if recorded is not None and sha256_file(path) != recorded.get("sha256"):
                raise ValueError(f"shard {path} is not the file this dataset's manifest recorded (sha256 "
                                 f"differs): it changed after it was written; delete it to regenerate")
            if recorded is not None:
                man["envs"][str(env)] = recorded
                summary.envs_skipped.append(env)
                continue
            suspect.append(env)        # killed between rename and manifest write, or manifest lost
        todo[env] = [c for c in range(cfg.n_chunks) if not finished(env, c)]
    return todo, suspect


def chunk_key(env: int, chunk: int) -> str:
    return f"{int(env)}/{int(chunk)}"


def _generate(cfg: GenerateConfig, out: Path, progress: bool) -> GenerationSummary:
    h = cfg.config_hash()
    man = read_manifest(out)
    if man is not None and man["config_hash"] != h:
        raise ValueError(f"{out} holds a dataset of another config (hash {man['config_hash']}, this config "
                         f"{h}); use another --out or delete it")
    fresh = new_manifest(cfg)
    if man is not None:
        fresh["envs"] = {k: v for k, v in man["envs"].items() if int(k) in cfg.split_of}
        fresh["wall_seconds"] = float(man.get("wall_seconds", 0.0))
        fresh["chunks"] = dict(man.get("chunks", {}))
    man = fresh
    summary = GenerationSummary(out, man)
    todo, suspect = _plan_work(cfg, out, man, summary)
    write_manifest(out, man)

    t0 = time.perf_counter()
    total_runs = len(cfg.envs) * cfg.pairs_per_env * cfg.runs_per_pair
    todo_pairs = sum(len(cfg.chunk_range(c)) for cs in todo.values() for c in cs)
    done_runs = total_runs - todo_pairs * cfg.runs_per_pair
    from tqdm.auto import tqdm
    bar = tqdm(total=total_runs, initial=done_runs, unit="run", desc="expert runs", dynamic_ncols=True,
               disable=not progress, file=sys.stderr, smoothing=0.1)
    failed = 0

    def finish(env: int) -> None:
        if env in suspect:
            man["envs"][str(env)] = confirm_shard(cfg, out, env)     # raises, chunks kept, if edited
            summary.envs_skipped.append(env)
        else:
            man["envs"][str(env)] = assemble_shard(cfg, out, env)
            summary.envs_generated.append(env)
        for c in range(cfg.n_chunks):
            man["chunks"].pop(chunk_key(env, c), None)
        man["wall_seconds"] = fresh_wall + time.perf_counter() - t0
        write_manifest(out, man)

    fresh_wall = man["wall_seconds"]
    try:
        for env in [e for e, cs in todo.items() if not cs]:      # all chunks done, shard not yet written
            finish(env)
        remaining = {e: set(cs) for e, cs in todo.items() if cs}
        # absolute: Ray workers on other nodes do not share this process's working directory
        tasks = [(cfg.as_dict(), str(out.resolve()), e, c) for e, cs in remaining.items() for c in sorted(cs)]
        for st in execute(tasks, cfg.backend, cfg.workers, cfg.ray_address):
            summary.runs_this_call += st["runs"]
            failed += st["runs"] - st["runs_ok"]
            bar.update(st["runs"])
            bar.set_postfix(failed=failed, envs=f"{len(man['envs'])}/{len(cfg.envs)}", refresh=False)
            if not chunk_path(out, st["env"], st["chunk"]).exists():
                raise ValueError(f"a worker finished env {st['env']} chunk {st['chunk']} but its file is not "
                                 f"under {out}: with --backend ray the output directory must be on a "
                                 f"filesystem shared by every node")
            man["chunks"][chunk_key(st["env"], st["chunk"])] = st["sha256"]
            remaining[st["env"]].discard(st["chunk"])
            if remaining[st["env"]]:
                write_manifest(out, man)          # the chunk is now one a resume may reuse
            else:
                finish(st["env"])
    finally:
        bar.close()
        try:
            (out / ".partial").rmdir()          # only when empty: nothing left to resume
        except OSError:
            pass
        summary.wall_seconds = time.perf_counter() - t0
        man["wall_seconds"] = fresh_wall + summary.wall_seconds
        write_manifest(out, man)
    return summary
