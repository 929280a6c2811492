#!/usr/bin/env bash
# The prepared GPU check (see benchmarks/device_check.py): on one H100 / H200, <= 10 minutes,
#   benchmarks/device_check.sh --out device_check.json
# DEVICE_CHECK_TINY=1 (or --tiny) runs the same pipeline at tiny scale on the CPU.
set -euo pipefail
cd "$(dirname "$0")/.."
exec "${PYTHON:-python}" benchmarks/device_check.py "$@"
