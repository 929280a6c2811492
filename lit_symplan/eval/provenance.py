"""What produced a results file, and the checks that keep its numbers where they belong.

``results.npz`` carries ``provenance`` (JSON; ``results.py``), a copy goes to metrics.json:

    schema      1
    planner     {name, kind, cell, state_space}
    training    None for a classical planner or a floor; for a checkpoint (read from it, never
                from the command line): {ckpt, ckpt_sha256, frame, mechanism, objective,
                prior_modes, network, parameters, train_envs, train_env_ids, val_envs,
                train_paths, data_root, data_manifest_sha256, data_directions, data_config_hash,
                epochs, steps, seed, recipe}; data_directions (the data config's ``directions``,
                None = every direction) and data_config_hash come from the data's manifest and
                are absent for a checkpoint written before they were recorded (or trained on a
                directory without a manifest)
    protocol    {problems: heldout | seen | training_pairs | clutter, full, queries,
                 environments, envs, pairs, clutter, samples, steps, seed, temperature,
                 precision, guidance, frame_averaging}
    code        {version, commit}

``full`` is True only for the paper's protocol: the 500 held-out problems (envs 250..299 x 10
pairs, 40 obstacles) and, for a learned planner, 20 samples of 8 steps. The paper's figures are
printed beside a run only when it is full; anything else is labelled ("subset, 6 queries").

``verify`` re-derives what the file itself can say (the problems, their number, the samples)
and, when the checkpoint named is on disk, everything about training, and refuses a
provenance that disagrees. ``config_key`` is the provenance without the seeds: runs with equal
keys are seeds of one configuration.
"""
from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np

from ..constants import HELDOUT_ENVS, HELDOUT_PAIRS

SCHEMA = 1
PAPER_SAMPLES, PAPER_STEPS = 20, 8
HELDOUT_QUERIES = len(HELDOUT_ENVS) * HELDOUT_PAIRS
# what may differ between seeds of one configuration (dotted paths into the provenance); the data
# config hash covers the splits too, so data/cpu and data/cpu_scaling240 give one 60-environment model
# the same paths under two hashes: the data's variant (config_key's training.data) is what counts
SEED_FIELDS = ("training.seed", "training.ckpt", "training.ckpt_sha256", "training.data_root",
               "training.data_manifest_sha256", "training.data_config_hash", "protocol.seed", "code")


def _class_name(spec) -> str | None:
    """'lit_symplan.frames.Reduced' -> 'Reduced' from a jsonargparse class spec (or None)."""
    if not isinstance(spec, dict) or "class_path" not in spec:
        return None
    return str(spec["class_path"]).rsplit(".", 1)[-1]


def _init_args(spec) -> dict:
    return dict(spec.get("init_args") or {}) if isinstance(spec, dict) else {}


def env_span(ids) -> str:
    """[0, 1, 2, 5] -> '0-2,5': a compact, exact list of environment numbers."""
    ids = sorted(int(i) for i in ids)
    parts, i = [], 0
    while i < len(ids):
        j = i
        while j + 1 < len(ids) and ids[j + 1] == ids[j] + 1:
            j += 1
        parts.append(str(ids[i]) if i == j else f"{ids[i]}-{ids[j]}")
        i = j + 1
    return ",".join(parts)


def checkpoint_training(path) -> dict:
    """The training record of a checkpoint, read from the file (hyperparameters, the data
    module's state, the trainer's counters); ValueError if the file is not a checkpoint."""
    from ..data.manifest import sha256_file
    from ..lightning.checkpoint_file import read_checkpoint
    ck = read_checkpoint(path)
    hp = ck.get("hyper_parameters") or {}
    field = _init_args(hp.get("field"))
    frame = field.get("frame")
    net = field.get("network")
    net_args = _init_args(net)
    objective = hp.get("objective")
    obj_args = _init_args(objective)
    dm = ck.get("datamodule_hyper_parameters") or {}
    state = ck.get("ExpertDataModule") or {}
    train_ids = state.get("train_env_ids")
    aug = hp.get("augmentation")
    params = int(sum(int(np.prod(v.shape)) for k, v in ck["state_dict"].items()
                     if k.startswith("field.") and hasattr(v, "shape")))
    return {
        "ckpt": str(Path(path).resolve()), "ckpt_sha256": sha256_file(Path(path)),
        "cell": hp.get("name"),
        "frame": _class_name(frame),
        "mechanism": _class_name(aug) if aug else "none",
        "objective": _class_name(objective),
        "prior_modes": obj_args.get("prior_modes"),
        "network": {"class": _class_name(net), "channels": net_args.get("channels"),
                    "blocks": net_args.get("n_blocks"),
                    "local_geometry": bool(net_args.get("local_geometry"))},
        "parameters": params,
        "train_envs": len(train_ids) if train_ids is not None else dm.get("train_envs"),
        "train_env_ids": env_span(train_ids) if train_ids is not None else None,
        "val_envs": len(state["val_env_ids"]) if state.get("val_env_ids") is not None else dm.get("val_envs"),
        "train_paths": state.get("train_paths"),
        "data_root": dm.get("root"),
        "data_manifest_sha256": state.get("manifest_sha256"),
        # only where the checkpoint recorded them: an absent key is "not recorded", None is "every direction"
        **({"data_directions": state["directions"], "data_config_hash": state.get("config_hash")}
           if "directions" in state else {}),
        "epochs": int(ck["epoch"]) + 1 if "epoch" in ck else None,
        "steps": int(ck["global_step"]) if "global_step" in ck else None,
        "seed": state.get("seed", dm.get("seed")),
        "recipe": {"lr": hp.get("lr"), "weight_decay": hp.get("weight_decay"),
                   "warmup_steps": hp.get("warmup_steps"), "ema_decay": hp.get("ema_decay"),
                   "batch_size": dm.get("batch_size"), "prior_std": obj_args.get("prior_std"),
                   "prior_modes": obj_args.get("prior_modes"),
                   "model_precision": hp.get("precision")},
    }


def code_record() -> dict:
    """The package version and, in a git checkout, the commit (with '+dirty' for local edits)."""
    from importlib.metadata import PackageNotFoundError, version
    try:
        ver = version("lit_symplan")
    except PackageNotFoundError:
        ver = None
    here = Path(__file__).resolve().parent
    commit = None
    try:
        head = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True,
                              text=True, timeout=10)
        if head.returncode == 0:
            commit = head.stdout.strip()
            dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--", str(here.parent)],
                                   capture_output=True, text=True, timeout=10)
            if dirty.returncode == 0 and dirty.stdout.strip():
                commit += "+dirty"
    except (OSError, subprocess.SubprocessError):
        commit = None
    return {"version": ver, "commit": commit}


def problems_kind(config: dict) -> str:
    """heldout | seen | training_pairs | clutter, from evaluate's config block."""
    if config.get("pairs_from") == "training":
        return "training_pairs"
    if config.get("scenes") == "seen":
        return "seen"
    if config.get("clutter") is not None:
        return "clutter"
    return "heldout"


def is_full(problems: str, queries: int, environments: int, kind: str, samples: int, steps) -> bool:
    """The paper's protocol: 500 held-out problems over 50 environments; learned: 20 x 8."""
    if problems != "heldout" or queries != HELDOUT_QUERIES or environments != len(HELDOUT_ENVS):
        return False
    return kind != "learned" or (samples == PAPER_SAMPLES and steps == PAPER_STEPS)


def make_provenance(d, metrics: dict) -> dict:
    """The provenance of one evaluation: ``d`` its results mapping, ``metrics`` what ``evaluate``
    assembled (its ``config``, ``cell``, ``ckpt``); training is read from the checkpoint."""
    cfg = metrics.get("config") or {}
    Q, K = np.shape(d["free"])
    E = int(len(np.asarray(d["env_index"])))
    kind = str(np.asarray(d.get("kind", "learned")))
    problems = problems_kind(cfg)
    steps = cfg.get("steps") if kind == "learned" else None
    ckpt = metrics.get("ckpt")
    return {
        "schema": SCHEMA,
        "planner": {"name": str(np.asarray(d.get("planner_name", ""))), "kind": kind,
                    "cell": metrics.get("cell"), "state_space": str(np.asarray(d.get("state_space", "r3")))},
        "training": checkpoint_training(ckpt) if ckpt else None,
        "protocol": {"problems": problems, "full": is_full(problems, int(Q), E, kind, int(K), steps),
                     "queries": int(Q), "environments": E, "envs": env_span(np.asarray(d["env_index"])),
                     "pairs": cfg.get("pairs"), "clutter": cfg.get("clutter"), "samples": int(K),
                     "steps": steps, "seed": cfg.get("seed"), "temperature": cfg.get("temperature", 1.0),
                     "precision": cfg.get("precision"), "guidance": cfg.get("guidance"),
                     "frame_averaging": cfg.get("frame_averaging"), "hybrid": cfg.get("hybrid")},
        "code": code_record(),
    }


def require(d, name: str = "results") -> dict:
    """The provenance of a loaded results mapping; ValueError if it has none."""
    p = d.get("provenance") if hasattr(d, "get") else None
    if not p:
        raise ValueError(f"{name} has no provenance (written before results recorded what produced "
                         f"them): rerun `evaluate` on its checkpoint or planner")
    if p.get("schema") != SCHEMA:
        raise ValueError(f"{name}: provenance schema {p.get('schema')!r} is not {SCHEMA}")
    return p


def _derived_problems(d) -> str:
    """What the file's own environments say: heldout (all >= 250, at the paper's clutter) or not."""
    from .results import on_heldout_protocol
    envs = np.asarray(d["env_index"])
    if on_heldout_protocol(d):
        return "heldout"
    return "seen" if np.any(envs < HELDOUT_ENVS.start) else "clutter"


def verify(d, name: str = "results", check_checkpoint: bool = True) -> dict:
    """Re-derive the provenance's claims from the file (and from its checkpoint when that is on
    disk); ValueError naming the first disagreement. Returns the provenance."""
    p = require(d, name)
    prot, planner = p.get("protocol") or {}, p.get("planner") or {}
    Q, K = np.shape(d["free"])
    E = int(len(np.asarray(d["env_index"])))
    kind = str(np.asarray(d.get("kind", "learned")))
    derived = {"queries": int(Q), "samples": int(K), "environments": E,
               "envs": env_span(np.asarray(d["env_index"]))}
    for k, v in derived.items():
        if prot.get(k) != v:
            raise ValueError(f"{name}: provenance says {k} {prot.get(k)!r}, the file holds {v!r}")
    if planner.get("kind") != kind or planner.get("name") != str(np.asarray(d.get("planner_name", ""))):
        raise ValueError(f"{name}: provenance names planner {planner.get('name')!r} ({planner.get('kind')}), "
                         f"the file {str(np.asarray(d.get('planner_name', '')))!r} ({kind})")
    stated = prot.get("problems")
    space = str(np.asarray(d.get("state_space", "r3")))
    if space == "r3":
        got = _derived_problems(d)
        if (stated == "heldout") != (got == "heldout"):
            raise ValueError(f"{name}: provenance says the problems are {stated!r}, but its environments "
                             f"and obstacles say {got!r}")
    full = is_full(stated, int(Q), E, kind, int(K), prot.get("steps"))
    if bool(prot.get("full")) != full:
        raise ValueError(f"{name}: provenance says full protocol {prot.get('full')}, the file says {full}")
    tr = p.get("training")
    if check_checkpoint and tr and tr.get("ckpt") and Path(tr["ckpt"]).is_file():
        now = checkpoint_training(tr["ckpt"])
        now["ckpt"] = tr["ckpt"]
        if now["ckpt_sha256"] != tr.get("ckpt_sha256"):
            raise ValueError(f"{name}: checkpoint {tr['ckpt']} is not the one these results were "
                             f"evaluated with (sha256 differs)")
        for k, v in now.items():
            if tr.get(k) != v:
                raise ValueError(f"{name}: provenance says training {k} {tr.get(k)!r}, its checkpoint "
                                 f"{tr['ckpt']} says {v!r}")
    return p


#: checkpoints written before the data's ``directions`` was recorded: their data root's directory
#: name -> the ``directions`` the preset that writes it generates (configs/data/<name>.yaml's ``out``).
LEGACY_DATA_DIRS = {"cpu_one_direction": 1}


def data_directions(p: dict) -> int | None:
    """The ``directions`` of a run's training data (None: every direction, or no training): the
    checkpoint's record (``training.data_directions``, from the data's manifest) where it has one;
    else, for a checkpoint older than that record, the legacy rule by its data root's directory name
    (``LEGACY_DATA_DIRS``), which misses such data generated into another directory."""
    tr = p.get("training") or {}
    if "data_directions" in tr:
        return tr["data_directions"]
    root = tr.get("data_root")
    return LEGACY_DATA_DIRS.get(Path(str(root)).name) if root else None


def data_variant(p: dict) -> str | None:
    """The training data's variant, 'directions=K' for data whose start-goal pairs lie along K axes per
    environment; None for the ordinary data or a planner without training. A model trained on a
    variant is a configuration of its own, never a seed of its cell's ordinary runs."""
    k = data_directions(p)
    return None if k is None else f"directions={k}"


def variant_words(v: str) -> str:
    """'directions=1' -> what the variant is, in words."""
    k = int(v.removeprefix("directions="))
    return (f"{'one start-goal direction' if k == 1 else f'{k} start-goal directions'} per environment, "
            f"`directions: {k}` in the data config")


def config_key(p: dict) -> dict:
    """The provenance without the fields that may differ between seeds of one configuration, with
    the training data's variant (``training.data``: ``data_variant``, "ordinary" for the rest)."""
    import copy
    q = copy.deepcopy(p)
    for path in SEED_FIELDS:
        node, *rest = path.split(".")
        if not rest:
            q.pop(node, None)
        elif isinstance(q.get(node), dict):
            q[node].pop(rest[0], None)
    if isinstance(q.get("training"), dict):
        q["training"]["data"] = data_variant(p) or "ordinary"
    return q


def first_difference(a: dict, b: dict, prefix: str = "") -> str | None:
    """The dotted path of the first field where two nested dicts differ, or None. A field one side
    does not record (None: a checkpoint written before it was recorded) is not a difference."""
    for k in sorted(set(a) | set(b)):
        x, y = a.get(k), b.get(k)
        if isinstance(x, dict) and isinstance(y, dict):
            sub = first_difference(x, y, f"{prefix}{k}.")
            if sub:
                return sub
        elif x != y and x is not None and y is not None:
            return f"{prefix}{k} ({x!r} vs {y!r})"
    return None


def label(p: dict) -> str:
    """What a run's numbers are, in words: 'held-out protocol, 500 queries', 'subset of the
    held-out protocol, 6 queries', 'seen environments, 200 queries', ..."""
    prot = p.get("protocol") or {}
    n, kind = prot.get("queries"), prot.get("problems")
    if prot.get("full"):
        return f"held-out protocol, {n} queries"
    if kind == "heldout" and n == HELDOUT_QUERIES:
        return (f"held-out problems, {prot.get('samples')} samples x {prot.get('steps')} steps "
                f"(the paper's protocol is {PAPER_SAMPLES} x {PAPER_STEPS})")
    what = {"heldout": "subset of the held-out protocol", "seen": "seen environments",
            "training_pairs": "training pairs", "clutter": f"{prot.get('clutter')}-obstacle layouts"}
    return f"{what.get(kind, kind)}, {n} queries"


def train_envs(p: dict):
    tr = p.get("training") or {}
    return tr.get("train_envs")


def epochs(p: dict):
    tr = p.get("training") or {}
    return tr.get("epochs")
