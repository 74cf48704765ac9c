#!/usr/bin/env bash
# Two threads against one on a filling, phase by phase: from each checkpoint
# of a run (the same scene), the run resumes for WINDOW wall seconds on one
# thread and on two, alternated ROUNDS times, and the steps per second it
# made between the status written after WARM seconds and the last one are
# compared. A filling's phases differ (a thin stream early, a growing heap
# later), so the whole run's speed-up is the phases' weighted by the wall
# time the run spent in each (bench/RESULTS.md, "Two threads on the paper's
# filling").
#   bench/run_filling_threads.sh SEGFILLD SCENE CKPT... [ROUNDS=2] [WINDOW=60] [WARM=10]
# CKPT "start" runs the scene from its beginning.
# One line per run:
#   ckpt FILE t SIM_S released N threads T steps_per_s X
# then per checkpoint the ratio of the means:
#   speedup FILE t SIM_S two_over_one R
set -euo pipefail
segfilld=$1 scene=$2
shift 2
ROUNDS=${ROUNDS:-2}
WINDOW=${WINDOW:-60}
WARM=${WARM:-10}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
field() {  # STATUS KEY: a number of the status file's progress (or its top level)
  python3 -c "import json,sys; s=json.load(open(sys.argv[1])); p=s.get('progress',{})
print(p.get(sys.argv[2], s.get(sys.argv[2], 0)))" "$1" "$2"
}
run_window() {  # CKPT THREADS: steps per second over the window
  local ckpt=$1 threads=$2
  rm -rf "$scratch/run" && mkdir -p "$scratch/run"
  [[ $ckpt == start ]] || cp "$ckpt" "$scratch/run/c.ckpt"
  OMP_WAIT_POLICY=PASSIVE "$segfilld" run "$scene" --out "$scratch/run/out" --threads "$threads" \
    --checkpoint "$scratch/run/c.ckpt" --status "$scratch/run/st.json" --status-interval 1 \
    >"$scratch/run/log" 2>&1 &
  local pid=$!
  sleep "$WARM"
  cp "$scratch/run/st.json" "$scratch/first.json"
  sleep $((WINDOW - WARM))
  cp "$scratch/run/st.json" "$scratch/last.json"
  kill -TERM "$pid"
  wait "$pid" || true
  local s0 s1 t0 t1
  s0=$(field "$scratch/first.json" step) s1=$(field "$scratch/last.json" step)
  t0=$(field "$scratch/first.json" updated_at_ms) t1=$(field "$scratch/last.json" updated_at_ms)
  awk -v a="$s0" -v b="$s1" -v x="$t0" -v y="$t1" 'BEGIN { printf "%.1f", (b - a) / ((y - x) / 1000) }'
  cp "$scratch/last.json" "$scratch/where.json"
}
for ckpt in "$@"; do
  sum1=0 sum2=0
  for ((round = 1; round <= ROUNDS; ++round)); do
    for threads in 1 2; do
      rate=$(run_window "$ckpt" "$threads")
      t=$(field "$scratch/where.json" simulated_time)
      released=$(field "$scratch/where.json" particles_released)
      printf "ckpt %s t %.2f released %s threads %d steps_per_s %s\n" "$ckpt" "$t" "$released" \
        "$threads" "$rate"
      if ((threads == 1)); then sum1=$(awk -v s="$sum1" -v r="$rate" 'BEGIN { print s + r }'); fi
      if ((threads == 2)); then sum2=$(awk -v s="$sum2" -v r="$rate" 'BEGIN { print s + r }'); fi
    done
  done
  awk -v f="$ckpt" -v t="$t" -v a="$sum1" -v b="$sum2" \
    'BEGIN { printf "speedup %s t %.2f two_over_one %.3f\n", f, t, b / a }'
done
