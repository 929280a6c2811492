"""How close training and sampling come to this machine's matmul peak, in one run.

    python benchmarks/roofline.py [--scales paper cpu] [--precisions bf16 32 (default: native)] [--batch 128]
                                  [--steps 4] [--queries 4] [--matmul 2048] [--threads 1]
                                  [--json out.json]

It measures, on ``--threads`` threads (default one):
  * the peak: FLOP/s of an ``--matmul``-squared matmul in bf16 and in fp32;
  * for each scale (configs/cells/reduced.yaml + configs/scale/<s>.yaml) and precision:
      - the training step (loss, backward, clip, AdamW, schedule, EMA: ``BareStepper`` of
        benchmarks/train_throughput.py) on a real batch of ``--batch`` samples;
      - one query, 20 samples x 8 Euler steps through ``Planner.sample(precision=...)``;
    each with its FLOPs counted by ``torch.utils.flop_counter.FlopCounterMode`` (matmuls and
    convolutions, forward and backward), its achieved FLOP/s as a fraction of the measured
    peak of the precision used, and its time over the roofline time (counted FLOPs / peak);
    for the query also the FLOPs it would count with the obstacle encoder run at every Euler
    step (the field as written, without ``Planner``'s once-per-call memo).
Times are the best of the timed repeats (the minimum filters out other processes' load, for
the peak and the work alike).

Every row is also read against the machine's **fastest native matmul rate**: the best of the
measured peaks of the precisions this CPU runs natively (fp32 always; bf16 only with AMX or
AVX512-BF16, ``lit_symplan.precision.native_bf16``), measured in the same run whatever
``--precisions`` says, so one target holds on any CPU. The targets are then judged, each "met" or
"not met": a query (20 x 8, in ``Planner.sample``'s default precision) at most 3x (``cpu``) / 2x
(``paper``) its roofline time at that rate; a training step (its fastest measured precision) at
least 40% (``cpu``) / 50% (``paper``) of that rate. The CPU's model name is printed and recorded.
The last line is a one-line summary.
"""
from __future__ import annotations

import argparse
import json
import logging
import os
import platform
import sys
import warnings
from pathlib import Path

import torch
from torch.utils.flop_counter import FlopCounterMode

sys.path[:0] = [str(Path(__file__).resolve().parents[1]),
                str(Path(__file__).resolve().parent)]  # this checkout
from train_throughput import BareStepper, config_for, make_batches, query_setup, query_times  # noqa: E402

DTYPES = {"bf16": torch.bfloat16, "32": torch.float32}
QUERY_SAMPLES, QUERY_STEPS = 20, 8
# (scale, what) -> the target against the fastest native matmul rate
QUERY_TARGET_X = {"cpu": 3.0, "paper": 2.0}           # at most this many times the roofline time
TRAIN_TARGET_FRACTION = {"cpu": 0.40, "paper": 0.50}  # at least this fraction of the rate


def counted_flops(fn) -> int:
    """Matmul/convolution FLOPs of one call of fn (forward and backward), by torch's counter."""
    with FlopCounterMode(display=False) as counter:
        fn()
    return int(counter.get_total_flops())


def matmul_peak(n: int, precision: str, repeats: int) -> float:
    """FLOP/s of an n x n @ n x n matmul in that precision (best of ``repeats``)."""
    a = torch.randn(n, n).to(DTYPES[precision])
    b = torch.randn(n, n).to(DTYPES[precision])
    return 2 * n ** 3 / min(query_times(lambda: a @ b, repeats, warmup=2))


def train_step(cfg, batches, precision: str, steps: int, warmup: int) -> tuple[int, float]:
    """(counted FLOPs, best seconds) of one training step."""
    stepper = BareStepper(cfg, precision)
    for b in batches[:warmup]:
        stepper.step(b)
    with torch.autocast("cpu", dtype=torch.bfloat16, enabled=precision == "bf16"):
        flops = counted_flops(lambda: stepper.objective.loss(stepper.field, batches[0]).backward())
    stepper.opt.zero_grad(set_to_none=True)
    return flops, min(stepper.step(b) for b in batches[warmup:warmup + steps])


def query(cfg, precision: str, n: int) -> tuple[int, float, int]:
    """(counted FLOPs, best seconds) of one query through ``Planner.sample``, and the FLOPs of
    the same integration with the field called as written (the obstacle encoder at every step)."""
    planner, scene, s, g = query_setup(cfg)
    gen = torch.Generator().manual_seed(0)

    def run():
        planner.sample(scene, s, g, num_samples=QUERY_SAMPLES, steps=QUERY_STEPS, generator=gen,
                       precision=precision)

    sc = scene.to_torch(torch.float32).repeat(QUERY_SAMPLES)
    st, gt = (torch.as_tensor(p, dtype=torch.float32).expand(QUERY_SAMPLES, 3) for p in (s, g))
    with torch.autocast("cpu", dtype=torch.bfloat16, enabled=precision == "bf16"):
        as_written = counted_flops(lambda: planner.objective.sample(planner.field, sc, st, gt,
                                                                    steps=QUERY_STEPS))
    return counted_flops(run), min(query_times(run, n, warmup=1)), as_written


def row(scale: str, what: str, precision: str, flops: int, seconds: float, peak: float,
        native: float) -> dict:
    """One measurement read against its own precision's peak and against the fastest native rate."""
    return {"scale": scale, "what": what, "precision": precision, "gflop": flops / 1e9, "ms": 1e3 * seconds,
            "gflop_per_s": flops / seconds / 1e9, "fraction_of_peak": flops / seconds / peak,
            "roofline_ms": 1e3 * flops / peak, "times_roofline": seconds * peak / flops,
            "fraction_of_native": flops / seconds / native, "times_native_roofline": seconds * native / flops}


def native_precisions() -> list[str]:
    """The precisions this CPU multiplies natively: fp32, and bf16 with AMX or AVX512-BF16."""
    from lit_symplan.precision import native_bf16
    return ["32"] + (["bf16"] if native_bf16("cpu") else [])


def verdicts(rows: list[dict], default_precision: str) -> list[dict]:
    """The speed targets against the fastest native rate: the query in ``Planner.sample``'s default
    precision, the training step in its fastest measured precision; scales without a target skipped."""
    out = []
    for scale in dict.fromkeys(r["scale"] for r in rows):
        q = [r for r in rows if r["scale"] == scale and r["what"].startswith("query")
             and r["precision"] == default_precision]
        if q and scale in QUERY_TARGET_X:
            x = q[0]["times_native_roofline"]
            out.append({"target": f"{scale} query <= {QUERY_TARGET_X[scale]:g}x roofline", "value": x,
                        "precision": default_precision, "met": x <= QUERY_TARGET_X[scale]})
        tr = [r for r in rows if r["scale"] == scale and r["what"].startswith("train")]
        if tr and scale in TRAIN_TARGET_FRACTION:
            best = max(tr, key=lambda r: r["fraction_of_native"])
            out.append({"target": f"{scale} train >= {100 * TRAIN_TARGET_FRACTION[scale]:.0f}% of rate",
                        "value": best["fraction_of_native"], "precision": best["precision"],
                        "met": best["fraction_of_native"] >= TRAIN_TARGET_FRACTION[scale]})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cell", default="reduced")
    ap.add_argument("--scales", nargs="+", default=["paper", "cpu"], choices=["tiny", "cpu", "paper"])
    ap.add_argument("--precisions", nargs="+", default=None, choices=list(DTYPES),
                    help="default: the CPU's native ones (bf16 without AMX or AVX512-BF16 is emulated and "
                         "takes many minutes at the paper size)")
    ap.add_argument("--batch", type=int, default=128)
    ap.add_argument("--steps", type=int, default=4, help="timed training steps")
    ap.add_argument("--warmup", type=int, default=2, help="untimed training steps")
    ap.add_argument("--queries", type=int, default=4, help="timed queries")
    ap.add_argument("--matmul", type=int, default=2048, help="matmul size for the peak")
    ap.add_argument("--matmul-repeats", type=int, default=10)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    for k in ("batch", "steps", "queries", "matmul", "matmul_repeats", "threads"):
        if getattr(args, k) < 1:
            ap.error(f"--{k.replace('_', '-')} must be >= 1, got {getattr(args, k)}")
    if args.warmup < 0:
        ap.error(f"--warmup must be >= 0, got {args.warmup}")
    torch.set_num_threads(args.threads)
    os.environ.setdefault("WANDB_MODE", "offline")
    logging.getLogger("lightning.pytorch").setLevel(logging.ERROR)
    warnings.filterwarnings("ignore")

    from lit_symplan.eval.protocol import device_name
    from lit_symplan.precision import resolve_precision
    natives = native_precisions()
    args.precisions = args.precisions or natives
    peaks = {p: matmul_peak(args.matmul, p, args.matmul_repeats)
             for p in dict.fromkeys([*args.precisions, *natives])}
    native_p = max(natives, key=lambda p: peaks[p])
    native = peaks[native_p]
    cpu = device_name("cpu")
    default = resolve_precision("auto", torch.device("cpu"), torch.float32)
    print(f"{cpu}, torch {torch.__version__}, load average {os.getloadavg()[0]:.1f}")
    for p, r in peaks.items():
        tag = ", native" if p in natives else ""
        print(f"matmul {args.matmul}^2 {p:>4}: {r / 1e9:8.1f} GFLOP/s (peak{tag})")
    print(f"fastest native matmul rate: {native_p}, {native / 1e9:.1f} GFLOP/s; "
          f"Planner.sample's default (precision='auto') here: {default}")
    batches = make_batches(args.warmup + args.steps, args.batch)
    rows = []
    print(f"{'scale':<6}{'what':<12}{'prec':>5}{'GFLOP':>9}{'ms':>9}{'GFLOP/s':>9}{'of peak':>9}"
          f"{'roofline ms':>12}{'x roofline':>11}{'of native':>10}{'x native':>9}")
    for scale in args.scales:
        cfg = config_for(args.cell, scale)
        for prec in args.precisions:
            f, t = train_step(cfg, batches, prec, args.steps, args.warmup)
            rows.append(row(scale, f"train b{args.batch}", prec, f, t, peaks[prec], native))
            f, t, as_written = query(cfg, prec, args.queries)
            rows.append(row(scale, "query 20x8", prec, f, t,
                            peaks[prec], native) | {"gflop_encoder_every_step": as_written / 1e9})
            for r in rows[-2:]:
                print(f"{r['scale']:<6}{r['what']:<12}{r['precision']:>5}{r['gflop']:>9.2f}{r['ms']:>9.1f}"
                      f"{r['gflop_per_s']:>9.1f}{100 * r['fraction_of_peak']:>8.1f}%{r['roofline_ms']:>12.1f}"
                      f"{r['times_roofline']:>11.2f}{100 * r['fraction_of_native']:>9.1f}%"
                      f"{r['times_native_roofline']:>9.2f}")
            print(f"      (the same query with the obstacle encoder run at every step: "
                  f"{rows[-1]['gflop_encoder_every_step']:.2f} GFLOP)")
    judged = verdicts(rows, default)
    for v in judged:
        shown = f"{v['value']:.2f}x" if "query" in v["target"] else f"{100 * v['value']:.1f}%"
        print(f"target {v['target']}: {shown} ({v['precision']}) {'met' if v['met'] else 'not met'}")
    if args.json:
        Path(args.json).write_text(json.dumps({
            "machine": {"cpu": cpu, "arch": platform.machine(), "cores": os.cpu_count(),
                        "threads": args.threads, "torch": torch.__version__,
                        "load_average": os.getloadavg()[0]},
            "peak_gflop_per_s": {p: r / 1e9 for p, r in peaks.items()},
            "native": {"precisions": natives, "fastest": native_p, "gflop_per_s": native / 1e9},
            "default_precision": default, "rows": rows, "targets": judged}, indent=2))
    parts = [cpu, "peak " + ", ".join(f"{p} {r / 1e9:.0f}" for p, r in peaks.items()) + " GFLOP/s",
             f"native {native_p}"]
    parts += [f"{r['scale']} {r['what'].split()[0]} {r['precision']} {100 * r['fraction_of_peak']:.0f}% of "
              "peak "
              f"({r['times_roofline']:.1f}x roofline, {r['times_native_roofline']:.1f}x native)"
              for r in rows]
    parts += [f"{v['target']}: {'met' if v['met'] else 'not met'}" for v in judged]
    print("roofline: " + "; ".join(parts))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
