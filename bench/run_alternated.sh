#!/usr/bin/env bash
# Two builds of bench_settled_bed timed against each other on the yardstick
# bed, one at a time: A, then B, each alone on one vCPU (CPU, default 1),
# ROUNDS times. On a quiet host this is the better reading: bench/run_paired.sh
# runs both at once, and the two processes then share the last-level cache
# and the memory, which favours a change that moves fewer bytes
# (bench/RESULTS.md, opening). On a drifting host use that one.
#   bench/run_alternated.sh BIN_A BIN_B [ROUNDS=5] [STEPS=2000] [CPU=1] [FLAGS=...]
# One line per round with both rates and B/A. The bed is
# build/bench-data/settled_bed_20000.csv.
set -euo pipefail
[[ $# -eq 2 ]] || { sed -n '2,10p' "$0" >&2; exit 2; }
a=$(realpath "$1") b=$(realpath "$2")
ROUNDS=${ROUNDS:-5}
STEPS=${STEPS:-2000}
CPU=${CPU:-1}
FLAGS=${FLAGS:-}
cd "$(dirname "$0")/../build/bench-data"
[[ -f settled_bed_20000.csv ]] || { echo "no cached bed: run bench_settled_bed once" >&2; exit 1; }
rate() {  # BIN: particle-steps per second of one run
  # shellcheck disable=SC2086
  taskset -c "$CPU" nice -n -20 "$1" --particles 20000 --threads 1 --steps "$STEPS" \
    --bed settled_bed_20000.csv $FLAGS | grep -o 'particle_steps_per_s [0-9.e+]*' | cut -d' ' -f2
}
for ((round = 1; round <= ROUNDS; ++round)); do
  ra=$(rate "$a")
  rb=$(rate "$b")
  awk -v r="$round" -v ra="$ra" -v rb="$rb" 'BEGIN {
    printf "round %d A %.4g B %.4g B/A %.3f\n", r, ra, rb, rb / ra }'
done
