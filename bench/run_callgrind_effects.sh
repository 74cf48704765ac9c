#!/usr/bin/env bash
# Instructions per particle-step of segfill::Step for each set of effects,
# with and without the energy ledger (bench/RESULTS.md, "What each effect
# costs"): callgrind counts only Step, and (a 40-step run - a 20-step run) /
# (20 x particles) leaves the set-up out. Instruction counts do not drift
# with the machine's speed as times do. Valgrind does not run AVX-512, so
# this counts the AVX2 variant of the contact kernel.
#   bench/run_callgrind_effects.sh [BUILD=build]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
bin=$PWD/$BUILD/bench/bench_settled_bed
command -v valgrind >/dev/null || { echo "valgrind is not installed" >&2; exit 1; }
cd "$BUILD/bench-data"
[[ -f settled_bed_20000.csv ]] || "$bin" --particles 20000 --threads 2 --steps 1 >/dev/null
instructions() {  # STEPS [bench flags]: Step's instructions
  local steps=$1 out
  shift
  out=$(mktemp)
  valgrind --tool=callgrind --callgrind-out-file="$out" --toggle-collect='segfill::Step(*' \
    "$bin" --bed settled_bed_20000.csv --threads 1 --steps "$steps" "$@" >/dev/null 2>&1
  awk '/^summary:/ {print $2}' "$out"
  rm -f "$out"
}
for effects in "--rolling none --friction 0" "--rolling paper --friction 0" \
  "--rolling none --friction 0.3" "--rolling paper --friction 0.3" "--rolling epsd --friction 0.3"; do
  for ledger in 1 0; do
    # shellcheck disable=SC2086
    short=$(instructions 20 $effects --energy-balance $ledger)
    # shellcheck disable=SC2086
    long=$(instructions 40 $effects --energy-balance $ledger)
    echo "$effects energy_balance $ledger instructions_per_particle_step" \
      "$(( (long - short) / (20 * 20000) ))"
  done
done
