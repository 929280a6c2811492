"""A new user's first contact, timed: ``import torch`` (the floor), ``from lit_symplan import
Planner``, ``Planner.from_checkpoint``, ``fit --help`` and ``fit --help-full``, each a fresh
``python`` process, interleaved (the order rotates every repeat), so a loaded machine's drift is
billed to every command alike. Ratios are of medians against ``import torch`` in the same run.

    OMP_NUM_THREADS=1 python benchmarks/startup.py --repeats 5 [--compare-root /path/to/other/checkout]

``--compare-root`` times the same commands with another checkout first on ``PYTHONPATH`` (e.g.
the code before a change), in the same interleaving.
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CKPT = "checkpoints/fast_cpu.ckpt"
COMMANDS = {
    "import torch": ["-c", "import torch"],
    "from lit_symplan import Planner": ["-c", "from lit_symplan import Planner"],
    "Planner.from_checkpoint(fast_cpu)": ["-c", f"from lit_symplan import Planner; "
                                                f"Planner.from_checkpoint({CKPT!r})"],
    "fit --help": ["-m", "lit_symplan", "fit", "--help"],
    "fit --help-full": ["-m", "lit_symplan", "fit", "--help-full"],
}


def run_once(args: list[str], root: Path) -> tuple[float, int]:
    env = {**os.environ, "PYTHONPATH": str(root), "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS", "1")}
    t = time.perf_counter()
    r = subprocess.run([sys.executable, *args], cwd=root, env=env, capture_output=True, text=True)
    dt = time.perf_counter() - t
    if r.returncode != 0:
        raise RuntimeError(f"{args} failed in {root}: {r.stderr.strip().splitlines()[-1:]}")
    return dt, len(r.stdout.splitlines())


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="runs of each command (interleaved)")
    ap.add_argument("--compare-root", type=Path, default=None, help="another checkout, timed alongside")
    ap.add_argument("--skip-full", action="store_true", help="leave out fit --help-full (the slowest)")
    a = ap.parse_args(argv)
    roots = {"": ROOT} if a.compare_root is None else {"": ROOT, f" [{a.compare_root.name}]": a.compare_root}
    jobs = [(name + tag, args, root) for tag, root in roots.items() for name, args in COMMANDS.items()
            if not (a.skip_full and name == "fit --help-full")
            and not (tag and name == "fit --help-full")]      # the other checkout may have no --help-full
    times: dict[str, list[float]] = {j[0]: [] for j in jobs}
    lines: dict[str, int] = {}
    load0 = os.getloadavg()
    for r in range(a.repeats):
        for k in range(len(jobs)):
            name, args, root = jobs[(r + k) % len(jobs)]
            dt, n = run_once(args, root)
            times[name].append(dt)
            lines[name] = n
    load1 = os.getloadavg()
    floors = {tag: statistics.median(times["import torch" + tag]) for tag in roots}
    print(f"{cpu_name()}, {os.cpu_count()} cores, load average {load0[0]:.1f} at the start and "
          f"{load1[0]:.1f} at the end, {a.repeats} interleaved repeats, OMP_NUM_THREADS="
          f"{os.environ.get('OMP_NUM_THREADS', 'unset')}\n")
    print("| command | median s | min s | max s | median / import torch's | stdout lines |")
    print("|---|---|---|---|---|---|")
    for name, ts in times.items():
        tag = next((t for t in roots if t and name.endswith(t)), "")
        med = statistics.median(ts)
        print(f"| `{name}` | {med:.2f} | {min(ts):.2f} | {max(ts):.2f} | {med / floors[tag]:.2f}x | "
              f"{lines[name]} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
