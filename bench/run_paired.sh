#!/usr/bin/env bash
# Two builds of bench_settled_bed timed against each other on the yardstick
# bed, at the same moment: A on one vCPU and B on the other, one thread each,
# the vCPUs swapped every round. This host's speed drifts by a quarter within
# minutes, and at times one vCPU runs a quarter slower than the other (no
# steal is reported), so runs taken one after the other compare badly; two
# one-thread runs side by side each run at solo speed (bench/RESULTS.md).
# Each line gives both rates and B/A; the geometric mean of two consecutive
# rounds (one per placement) cancels a difference between the vCPUs.
#   bench/run_paired.sh BIN_A BIN_B [ROUNDS=6] [STEPS=1500] [FLAGS="--energy-balance 0"]
#     [FLAGS_A=...] [FLAGS_B=...]
# BIN_A and BIN_B: copies of build/bench/bench_settled_bed (copy the first
# away before rebuilding), or one binary twice with FLAGS_A and FLAGS_B
# (added to FLAGS for A and B: an option's cost). The bed is
# build/bench-data/settled_bed_20000.csv.
set -euo pipefail
[[ $# -eq 2 ]] || { sed -n '2,16p' "$0" >&2; exit 2; }
a=$(realpath "$1") b=$(realpath "$2")
ROUNDS=${ROUNDS:-6}
STEPS=${STEPS:-1500}
FLAGS=${FLAGS:-}
FLAGS_A=${FLAGS_A:-}
FLAGS_B=${FLAGS_B:-}
cd "$(dirname "$0")/../build/bench-data"
[[ -f settled_bed_20000.csv ]] || { echo "no cached bed: run bench_settled_bed once" >&2; exit 1; }
out_a=$(mktemp) out_b=$(mktemp)
trap 'rm -f "$out_a" "$out_b"' EXIT
rate() { grep -o 'particle_steps_per_s [0-9.e+]*' "$1" | cut -d' ' -f2; }
for ((round = 1; round <= ROUNDS; ++round)); do
  cpu_a=$((round % 2)) cpu_b=$((1 - round % 2))
  # shellcheck disable=SC2086
  taskset -c $cpu_a nice -n -20 "$a" --particles 20000 --threads 1 --steps "$STEPS" \
    --bed settled_bed_20000.csv $FLAGS $FLAGS_A >"$out_a" 2>&1 &
  # shellcheck disable=SC2086
  taskset -c $cpu_b nice -n -20 "$b" --particles 20000 --threads 1 --steps "$STEPS" \
    --bed settled_bed_20000.csv $FLAGS $FLAGS_B >"$out_b" 2>&1 &
  wait
  ra=$(rate "$out_a") rb=$(rate "$out_b")
  awk -v r="$round" -v ca="$cpu_a" -v ra="$ra" -v rb="$rb" 'BEGIN {
    printf "round %d A(cpu %d) %.4g B(cpu %d) %.4g B/A %.3f\n", r, ca, ra, 1 - ca, rb, rb / ra }'
done
