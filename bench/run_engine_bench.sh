#!/usr/bin/env bash
# The engine yardstick and the cost-per-effect table (bench/RESULTS.md).
#   bench/run_engine_bench.sh [BUILD=build] [STEPS=20000]
# Prints one line per run with particle-steps/s, peak memory per particle and
# the CPU steal (1/100 s, /proc/stat) during the run.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
STEPS=${STEPS:-20000}
bin=$PWD/$BUILD/bench/bench_settled_bed
mkdir -p "$BUILD/bench-data"
cd "$BUILD/bench-data"
steal() { awk '/^cpu /{print $9}' /proc/stat; }
run() {
  local before after
  before=$(steal)
  out=$("$bin" --steps "$STEPS" "$@")
  after=$(steal)
  echo "$out steal_cs $((after - before))"
}
# the yardstick: paper rolling, friction 0.3, 1 and 2 threads; then without
# the energy ledger (output.energy_balance false: what LAMMPS computes)
run --threads 1
run --threads 2
run --threads 1 --energy-balance 0
run --threads 2 --energy-balance 0
# each effect off and on, one thread
run --threads 1 --rolling none
run --threads 1 --rolling epsd
run --threads 1 --rolling none --friction 0
