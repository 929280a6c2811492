"""The prepared GPU check: tests, data, training and evaluation on one device, one JSON.

    python benchmarks/device_check.py [--out device_check.json] [--work DIR] [--budget 1000000]
                                      [--workers N] [--tiny] [--skip-tests]
    benchmarks/device_check.sh [same flags]             (DEVICE_CHECK_TINY=1 is --tiny)

On a CUDA device (sized for one H100 / H200 in <= 10 minutes) it
  1. runs the GPU-marked tests (``pytest -m gpu``: Planner, fit and evaluate on cuda, bf16-mixed);
  2. generates the paper-density data for 20 environments on all cores
     (``generate --config configs/data/density20.yaml --workers N``);
  3. trains the paper-scale world and reduced models (configs/scale/paper.yaml) for a fixed
     budget of ``--budget`` training samples (max_steps = budget / batch size), bf16-mixed;
  4. evaluates both on the 500 held-out problems (envs 250-299 x 10 pairs x 20 samples);
  5. writes one JSON: the device, every stage's wall time and status, training samples per
     wall-clock second of the whole ``fit`` call (start-up and validation included, so a lower
     bound on the training rate), and each model's free rate, best-of-k and seconds per query.
``--tiny`` runs the same stages at tiny scale on the CPU (a 4-environment data set, the tiny
network, a few steps, 2 environments x 1 pair) in well under a minute; the default test suite
runs it. A stage that fails is recorded with its one-line error and the later stages that need
it are skipped; the exit status is 0 only when every stage passed.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))          # this checkout's lit_symplan, not another installed copy
CONFIGS = ROOT / "configs"
CELLS = ("world", "reduced")

FULL = {"data_config": CONFIGS / "data" / "density20.yaml", "scale": "paper", "train_envs": 20, "val_envs": 1,
        "batch_size": 512, "num_workers": 8, "envs": "250-299", "pairs": 10, "samples": 20, "steps": 8,
        "chunk": 50}
TINY = {"data_config": None, "scale": "tiny", "train_envs": 2, "val_envs": 1, "batch_size": 16,
        "num_workers": 0,
        "envs": "250-251", "pairs": 1, "samples": 2, "steps": 2, "chunk": 2, "budget": 48}
TINY_DATA = """seed: 0
splits: {train: "0-1", val: "248-248"}
pairs_per_env: 4
runs_per_pair: 1
reversals: true
min_valid_runs: 1
chunk_pairs: 4
planner: {class_path: lit_symplan.planners.Expert}
"""


def device_info() -> dict:
    import torch
    info = {"torch": torch.__version__, "python": platform.python_version(), "cpu_cores": os.cpu_count(),
            "cuda": torch.cuda.is_available()}
    if info["cuda"]:
        info.update(device=torch.cuda.get_device_name(0), cuda_version=torch.version.cuda,
                    bf16=torch.cuda.is_bf16_supported())
    else:
        info["device"] = f"cpu ({platform.processor() or platform.machine()})"
    return info


class Stages:
    """Runs named stages, timing each and recording ok / error / skipped."""

    def __init__(self):
        self.record: dict[str, dict] = {}

    def run(self, name: str, fn, *needs: str):
        missing = [n for n in needs if not self.record.get(n, {}).get("ok")]
        if missing:
            self.record[name] = {"ok": False, "skipped": f"needs {', '.join(missing)}"}
            return None
        t0 = time.perf_counter()
        try:
            out = fn()
        except BaseException as exc:        # noqa: BLE001 - SystemExit from a CLI included; recorded
            if isinstance(exc, KeyboardInterrupt):
                raise
            msg = " ".join(f"{type(exc).__name__}: {exc}".split())[:500]
            self.record[name] = {"ok": False, "seconds": time.perf_counter() - t0, "error": msg}
            print(f"[device_check] {name} FAILED: {msg}", file=sys.stderr)
            traceback.print_exc()
            return None
        self.record[name] = {"ok": True, "seconds": time.perf_counter() - t0,
                             **(out if isinstance(out, dict) else {})}
        print(f"[device_check] {name}: {self.record[name]['seconds']:.1f} s", file=sys.stderr)
        return out


def gpu_tests() -> dict:
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-m", "gpu",
                           str(ROOT / "tests")], cwd=ROOT, capture_output=True, text=True)
    tail = proc.stdout.strip().splitlines()[-1:] or [""]
    if proc.returncode != 0:
        raise RuntimeError(f"pytest -m gpu exited {proc.returncode}: {tail[0]}")
    return {"summary": tail[0]}


def generate(cfg: dict, data: Path, work: Path, workers: int) -> dict:
    from lit_symplan.cli.main import main as cli
    config = cfg["data_config"]
    if config is None:
        config = work / "tiny_data.yaml"
        config.write_text(TINY_DATA)
    rc = cli(["generate", "--config", str(config), "--out", str(data), "--workers", str(workers),
              "--no-progress"])
    if rc != 0:
        raise RuntimeError(f"generate exited {rc}")
    manifest = json.loads((data / "manifest.json").read_text())
    return {"config": str(Path(config).relative_to(ROOT)) if Path(config).is_relative_to(ROOT) else "tiny",
            "workers": workers, "manifest_keys": sorted(manifest)[:8]}


def fit(cell: str, cfg: dict, data: Path, runs: Path, budget: int, accelerator: str, precision: str) -> dict:
    from lit_symplan.cli.train import make_cli
    out = runs / cell
    steps = max(1, budget // cfg["batch_size"])
    t0 = time.perf_counter()
    make_cli(["fit", "--config", str(CONFIGS / "cells" / f"{cell}.yaml"),
              "--config", str(CONFIGS / "scale" / f"{cfg['scale']}.yaml"),
              "--data.root", str(data), "--data.train_envs", str(cfg["train_envs"]),
              "--data.val_envs", str(cfg["val_envs"]), "--data.batch_size", str(cfg["batch_size"]),
              "--data.num_workers", str(cfg["num_workers"]),
              "--trainer.max_steps", str(steps), "--trainer.max_epochs", "-1",
              "--trainer.accelerator", accelerator, "--trainer.devices", "1",
              "--trainer.precision", precision,
              "--trainer.default_root_dir", str(out), "--trainer.logger", "CSVLogger",
              "--trainer.logger.save_dir", str(out), "--trainer.logger.name", "",
              "--trainer.logger.version", "run",
              "--trainer.enable_progress_bar", "false", "--trainer.enable_model_summary", "false",
              "--checkpoint.dirpath", str(out / "ckpt")])
    seconds = time.perf_counter() - t0
    ckpt = out / "ckpt" / "last.ckpt"
    if not ckpt.is_file():
        raise RuntimeError(f"fit wrote no {ckpt}")
    return {"steps": steps, "batch_size": cfg["batch_size"], "samples": steps * cfg["batch_size"],
            "fit_wall_s": seconds, "samples_per_wall_s": steps * cfg["batch_size"] / seconds,
            "precision": precision,
            "ckpt": str(ckpt)}


def evaluate(cell: str, cfg: dict, ckpt: str, evals: Path, device: str) -> dict:
    from lit_symplan.cli.evaluate import build_parser, run
    m = run(build_parser().parse_args([
        "--ckpt", ckpt, "--envs", cfg["envs"], "--pairs", str(cfg["pairs"]), "--samples", str(cfg["samples"]),
        "--steps", str(cfg["steps"]), "--chunk", str(cfg["chunk"]), "--device", device, "--precision", "auto",
        "--out", str(evals / cell), "--cell", cell, "--no-progress", "--no-floors", "--no-residual"]))
    return {k: m[k] for k in ("queries", "samples_per_query", "free", "best_of_k", "seconds_per_query",
                              "device")} | {
        "precision": m["config"]["precision"], "out": m["out"]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="device_check.json", help="the JSON to write")
    ap.add_argument("--work", default=None, help="directory for data, runs and results (default: a temp dir)")
    ap.add_argument("--budget", type=int, default=1_000_000, help="training samples per model")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="generate's worker processes")
    ap.add_argument("--tiny", action="store_true",
                    default=os.environ.get("DEVICE_CHECK_TINY", "") not in ("", "0"),
                    help="the same pipeline at tiny scale on the CPU (also DEVICE_CHECK_TINY=1)")
    ap.add_argument("--skip-tests", action="store_true", help="skip the pytest -m gpu stage")
    args = ap.parse_args(argv)
    if args.budget < 1 or args.workers < 1:
        ap.error(f"--budget and --workers must be >= 1, got {args.budget} and {args.workers}")
    os.environ.setdefault("WANDB_MODE", "offline")
    import torch

    from lit_symplan.precision import native_bf16

    cuda = torch.cuda.is_available()
    if not args.tiny and not cuda:
        ap.error("no CUDA device here: the full check is for a GPU machine (use --tiny on a CPU)")
    cfg = dict(TINY if args.tiny else FULL)
    budget = cfg.pop("budget", args.budget) if args.tiny else args.budget
    device = "cpu" if args.tiny else "cuda"
    accelerator = "cpu" if args.tiny else "gpu"
    precision = "bf16-mixed" if native_bf16(device) else "32-true"
    workers = 1 if args.tiny else args.workers
    tmp = None if args.work else tempfile.TemporaryDirectory(prefix="device_check_")
    work = Path(args.work or tmp.name)
    work.mkdir(parents=True, exist_ok=True)
    data, runs, evals = work / "data", work / "runs", work / "eval"

    t0 = time.perf_counter()
    st = Stages()
    if args.tiny or args.skip_tests:
        st.record["gpu_tests"] = {"ok": True, "skipped": "--tiny" if args.tiny else "--skip-tests"}
    else:
        st.run("gpu_tests", gpu_tests)
    st.run("generate", lambda: generate(cfg, data, work, workers))
    for cell in CELLS:
        st.run(f"fit_{cell}", lambda c=cell: fit(c, cfg, data, runs, budget, accelerator, precision),
               "generate")
    for cell in CELLS:
        st.run(f"evaluate_{cell}",
               lambda c=cell: evaluate(c, cfg, st.record[f"fit_{c}"]["ckpt"], evals, device),
               f"fit_{cell}")
    report = {"device": device_info(), "tiny": bool(args.tiny), "budget_samples": budget,
              "settings": {k: str(v) if isinstance(v, Path) else v for k, v in cfg.items()},
              "trainer_precision": precision, "stages": st.record, "total_seconds": time.perf_counter() - t0,
              "ok": all(r.get("ok") for r in st.record.values())}
    report["summary"] = {c: {"samples_per_wall_s": st.record[f"fit_{c}"].get("samples_per_wall_s"),
                             "free": st.record[f"evaluate_{c}"].get("free"),
                             "seconds_per_query": st.record[f"evaluate_{c}"].get("seconds_per_query")}
                         for c in CELLS}
    Path(args.out).write_text(json.dumps(report, indent=2))
    print(f"device_check {'ok' if report['ok'] else 'FAILED'} on {report['device']['device']} in "
          f"{report['total_seconds']:.0f} s: " + "; ".join(
              f"{c} {s['samples_per_wall_s'] or 0:.0f} samples/s (wall), "
              f"free {s['free'] if s['free'] is not None else 'n/a'}"
              for c, s in report["summary"].items()) + f" -> {args.out}")
    if tmp is not None:
        tmp.cleanup()
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
