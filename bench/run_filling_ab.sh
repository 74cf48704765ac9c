#!/usr/bin/env bash
# Two builds of segfilld on one filling scene, one thread each, run one after
# the other on one vCPU and alternated ROUNDS times (A B A B ...), so that the
# host's drift over minutes falls on both alike. A filling's cost depends on
# how often it rebuilds its contact list, which a settled-bed benchmark does
# not show. Each line gives one run's summary: wall time (s), particle-steps
# per second, neighbour-list rebuilds, particles released, and the energy
# balance's relative error.
#   bench/run_filling_ab.sh BIN_A BIN_B SCENE.json [ROUNDS=3] [CPU=1]
# BIN_A and BIN_B: copies of build/server/segfilld (copy the first away
# before rebuilding). SCENE.json should end itself (numerics.end.max_time).
set -euo pipefail
[[ $# -eq 3 ]] || { sed -n '2,12p' "$0" >&2; exit 2; }
a=$(realpath "$1") b=$(realpath "$2") scene=$(realpath "$3")
ROUNDS=${ROUNDS:-3}
CPU=${CPU:-1}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for ((round = 1; round <= ROUNDS; ++round)); do
  for side in A B; do
    bin=$a
    [[ $side == B ]] && bin=$b
    rm -rf "$work/out"
    OMP_WAIT_POLICY=PASSIVE taskset -c "$CPU" nice -n -20 "$bin" run "$scene" --out "$work/out" \
      --threads 1 >"$work/log" 2>&1 || { cat "$work/log" >&2; exit 1; }
    python3 - "$work/out/summary.json" "$round" "$side" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1]))["summary"]
print(f"round {sys.argv[2]} {sys.argv[3]} wall_s {s['wall_time']:.2f} "
      f"particle_steps_per_s {s['particle_steps_per_second']:.4g} "
      f"rebuilds {s['neighbor_rebuilds']} particles {s['particles']} "
      f"energy_relative_error {s['energy']['relative_error']:.2e}")
EOF
  done
done
