#!/usr/bin/env bash
# The compute-matched curves of docs/compute_matched.md: the shipped checkpoints at 1..32 steps
# and the classical planners, all on the 500 held-out problems, one thread each, then the report
# (success against N, NFE and seconds) and the OMPL benchmark log of the same results.
#   bash benchmarks/compute_matched_curves.sh [OUT]        (default outputs/compute_matched)
# Finished evaluations are kept (a folder with metrics.json is not run again).
set -euo pipefail
OUT=${1:-outputs/compute_matched}
PY=${PYTHON:-python}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1} MKL_NUM_THREADS=${MKL_NUM_THREADS:-1} NUMBA_NUM_THREADS=${NUMBA_NUM_THREADS:-1}
for p in straight rrt_connect chomp trajopt expert; do
  [ -f "$OUT/$p/metrics.json" ] || $PY -m lit_symplan evaluate --planner "$p" --out "$OUT/$p" --no-progress
done
for ck in best_cpu:reduced_local reduced_cpu:reduced world_cpu:world; do
  name=${ck%%:*}; cell=${ck##*:}
  [ -f "$OUT/$name/metrics.json" ] || $PY -m lit_symplan evaluate --ckpt "checkpoints/$name.ckpt" --cell "$cell" \
      --steps 1,2,4,8,16,32 --out "$OUT/$name" --no-progress --tag "checkpoint=$name"
done
RUNS=()
for r in straight rrt_connect chomp trajopt expert best_cpu reduced_cpu world_cpu; do RUNS+=("$OUT/$r"); done
$PY -m lit_symplan report "${RUNS[@]}" --out "$OUT/report"
$PY -m lit_symplan export-ompl "${RUNS[@]}" --out "$OUT/bench.log" --db "$OUT/bench.db"
if [ -n "${DOCS_FIGURES:-}" ]; then          # DOCS_FIGURES=docs/figures/compute_matched: the doc page's copies
  mkdir -p "$DOCS_FIGURES" && cp "$OUT"/report/fig3*.png "$DOCS_FIGURES"/
fi
