#!/usr/bin/env bash
# The two-thread bar (issue 6: at least 1.8x one thread on the 20k yardstick)
# against what this host lets two busy vCPUs do at all. Each round runs, one
# after the other:
#   solo  one thread alone on vCPU 1;
#   pair  two one-thread runs at once, on vCPU 0 and 1: their summed rate
#         over solo is the host's ceiling for two threads (shared cache,
#         memory and clock), whatever the engine does;
#   team  one run on two threads (OpenMP's default wait policy, or
#         OMP_WAIT_POLICY from the environment).
# One line per round: the rates, team/solo and pair/solo, and team/pair (how
# close the engine's team comes to the ceiling). The host's speed drifts
# within minutes, so read the ratios within a round, not the rates across.
#   bench/run_thread_scaling.sh [BUILD=build] [ROUNDS=6] [STEPS=1500] [FLAGS=...]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
ROUNDS=${ROUNDS:-6}
STEPS=${STEPS:-1500}
FLAGS=${FLAGS:-}
bin=$PWD/$BUILD/bench/bench_settled_bed
[[ -x $bin ]] || { echo "no $bin: build first" >&2; exit 1; }
cd "$BUILD/bench-data"
[[ -f settled_bed_20000.csv ]] || { echo "no cached bed: run bench_settled_bed once" >&2; exit 1; }
rate() {  # THREADS CPUS: particle-steps per second of one run
  # shellcheck disable=SC2086
  taskset -c "$2" nice -n -20 "$bin" --particles 20000 --threads "$1" --steps "$STEPS" \
    --bed settled_bed_20000.csv $FLAGS | grep -o 'particle_steps_per_s [0-9.e+]*' | cut -d' ' -f2
}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
for ((round = 1; round <= ROUNDS; ++round)); do
  solo=$(rate 1 1)
  rate 1 0 >"$scratch/a" &
  rate 1 1 >"$scratch/b"
  wait
  team=$(rate 2 0,1)
  awk -v r="$round" -v s="$solo" -v a="$(cat "$scratch/a")" -v b="$(cat "$scratch/b")" -v t="$team" \
    'BEGIN { printf "round %d solo %.4g pair %.4g + %.4g team %.4g team/solo %.3f pair/solo %.3f team/pair %.3f\n",
             r, s, a, b, t, t / s, (a + b) / s, t / (a + b) }'
done
