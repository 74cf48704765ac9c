#!/usr/bin/env bash
# What OpenMP's wait policy costs and saves (bench/RESULTS.md, "OpenMP waits
# on a shared machine"): the 20k yardstick on 2 threads with
# OMP_WAIT_POLICY=ACTIVE and PASSIVE, alternated, on an idle machine and beside
# one busy process (a second single-thread bench run), plus the demo filling
# to t = 1.5 s on 2 threads. POLICIES lists the policies to compare; one of
# the form PASSIVE+N is PASSIVE with a bounded spin of N turns
# (GOMP_SPINCOUNT=N, which libgomp honours under either policy).
#   bench/run_wait_policy.sh [BUILD=build] [REPS=2] [POLICIES="ACTIVE PASSIVE"]
# Prints one line per run with particle-steps/s and the CPU steal (1/100 s).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
REPS=${REPS:-2}
read -r -a policies <<<"${POLICIES:-ACTIVE PASSIVE}"
root=$PWD
bench=$root/$BUILD/bench/bench_settled_bed
segfilld=$root/$BUILD/server/segfilld
mkdir -p "$BUILD/bench-data"
cd "$BUILD/bench-data"
steal() { awk '/^cpu /{print $9}' /proc/stat; }
pss() { grep -o 'particle_steps_per_s [^ ]*' | cut -d' ' -f2; }
with_policy() {  # POLICY COMMAND...: the command under the policy
  local policy=$1
  shift
  if [[ $policy == *+* ]]; then
    OMP_WAIT_POLICY=${policy%%+*} GOMP_SPINCOUNT=${policy#*+} "$@"
  else
    env -u GOMP_SPINCOUNT OMP_WAIT_POLICY="$policy" "$@"
  fi
}

yardstick() {  # policy steps label
  local before
  before=$(steal)
  local rate
  rate=$(with_policy "$1" "$bench" --threads 2 --steps "$2" | pss)
  echo "yardstick threads 2 policy $1 $3 steps $2 particle_steps_per_s $rate steal_cs $(($(steal) - before))"
}

python3 - "$root/scenes/demo-glass-beads.json" demo-1.5s.json <<'EOF'
import json, sys
scene = json.load(open(sys.argv[1]))
scene["numerics"].setdefault("end", {})["max_time"] = 1.5
json.dump(scene, open(sys.argv[2], "w"))
EOF
filling() {  # policy
  local before
  before=$(steal)
  rm -rf "wait-demo-$1"
  with_policy "$1" "$segfilld" run demo-1.5s.json --out "wait-demo-$1" --threads 2 >/dev/null 2>&1
  python3 - "wait-demo-$1/summary.json" "$1" "$(($(steal) - before))" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1]))["summary"]
print("demo filling to 1.5 s threads 2 policy %s idle steps %s wall %.2f s particle_steps_per_s %.4g "
      "steal_cs %s" % (sys.argv[2], s["steps"], s["wall_time"], s["particle_steps_per_second"], sys.argv[3]))
EOF
}

for _ in $(seq "$REPS"); do
  for policy in "${policies[@]}"; do yardstick "$policy" 2000 idle; done
  for policy in "${policies[@]}"; do filling "$policy"; done
done
# beside one busy process: a single-thread bench run long enough to cover the measurement
"$bench" --threads 1 --steps 200000 >/dev/null &
busy=$!
sleep 2
for _ in $(seq "$REPS"); do
  for policy in "${policies[@]}"; do yardstick "$policy" 200 "beside-one-busy-process"; done
done
kill "$busy"
wait "$busy" 2>/dev/null || true
