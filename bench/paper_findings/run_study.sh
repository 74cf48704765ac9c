#!/usr/bin/env bash
# The paper-findings study (outside CI): runs the three demo scenes over
# several seeds and summarises I_seg, a1/a2 and the angle of repose per
# material with summarize.py. Usage:
#   bench/paper_findings/run_study.sh [SEGFILLD] [OUT_DIR] [SEEDS...]
# Defaults: build/server/segfilld, /tmp/segfill-study, seeds 1 2 3.
# Each demo takes about 50 s on 2 threads; --threads is set by THREADS (2).
# CONTAINER_HEIGHT (default 0.40 m, the demo scenes' 0.25 m with "keep") sets
# container.height and so the chute exit: in the 0.25 m demo container the
# piles of the rougher materials reach the chute exit and newly released
# particles land inside stuck ones (the run stops with an overlap error).
# SPIN_FLOOR (rad/s, default unset: the paper's law) sets rolling.spin_floor.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
segfilld="${1:-$root/build/server/segfilld}"
out="${2:-/tmp/segfill-study}"
shift $(( $# > 2 ? 2 : $# )) || true
seeds=("$@")
[ ${#seeds[@]} -eq 0 ] && seeds=(1 2 3)
threads="${THREADS:-2}"
height="${CONTAINER_HEIGHT:-0.40}"
floor_edit=""
[ -n "${SPIN_FLOOR:-}" ] && floor_edit=" | .rolling.spin_floor = $SPIN_FLOOR"
mkdir -p "$out"
for seed in "${seeds[@]}"; do
  for material in glass-beads ise-sand alumina; do
    dir="$out/$material-seed$seed"
    [ -f "$dir/summary.json" ] && continue
    scene="$out/$material-seed$seed.json"
    if [ "$height" = keep ]; then
      jq ".numerics.seed = $seed$floor_edit" "$root/scenes/demo-$material.json" > "$scene"
    else
      jq ".numerics.seed = $seed | .container.height = $height$floor_edit" "$root/scenes/demo-$material.json" > "$scene"
    fi
    echo "run $material seed $seed" >&2
    "$segfilld" run "$scene" --out "$dir" --threads "$threads" > "$dir.log" 2>&1 || echo "FAILED $dir" >&2
  done
done
python3 "$root/bench/paper_findings/summarize.py" "$out"
