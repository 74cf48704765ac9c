#!/usr/bin/env bash
# The calibration's synthetic recovery (outside CI): run the calibration heap
# at a known alpha, take its angle of repose as the "measured" one, fit alpha
# with `segfill calibrate` and check that the fit recovers the known alpha.
# Usage:
#   bench/calibration/run_recovery.sh [BUILD_DIR] [OUT_DIR]
# Defaults: build, /tmp/segfill-calibration. ALPHA (default 2e-05 s^2) is the
# target, TARGET_SEEDS (101 102 103) its seeds, apart from the fit's (1..SEEDS,
# default 3); WORKERS (1) jobs run at once, one engine thread each. The
# daemon's database stays in OUT_DIR, so a rerun reuses every finished job.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
build="${1:-$root/build}"
out="${2:-/tmp/segfill-calibration}"
alpha="${ALPHA:-2e-05}"
read -r -a target_seeds <<< "${TARGET_SEEDS:-101 102 103}"
seeds="${SEEDS:-3}"
workers="${WORKERS:-1}"
segfill="$build/client/segfill"
mkdir -p "$out"
export XDG_CACHE_HOME="$out/cache"

# a daemon of our own on a free loopback port
rm -f "$out/port"
nice "$build/server/segfilld" serve --data-dir "$out/daemon" --listen 127.0.0.1:0 \
    --port-file "$out/port" --workers "$workers" --threads-per-job 1 --calibrate 0 \
    > "$out/daemon.log" 2>&1 &
daemon=$!
trap 'kill $daemon 2>/dev/null; wait $daemon 2>/dev/null || true' EXIT
for _ in $(seq 100); do [ -s "$out/port" ] && break; sleep 0.1; done
export SEGFILL_SERVER="127.0.0.1:$(cat "$out/port")"

start=$(date +%s)
# the target: the template at ALPHA, one job per target seed, measured
angles=()
for seed in "${target_seeds[@]}"; do
  scene="$out/target-seed$seed.json"
  jq --argjson a "$alpha" --argjson s "$seed" \
     '(.materials[] | select(.name == "ise_sand")).alpha = $a | .numerics.seed = $s' \
     "$root/scenes/calibration-heap.json" > "$scene"
  job=$("$segfill" submit "$scene" --wait --quiet --label calibrate-target="$alpha" \
        | grep -o '^job [0-9]*' | head -1 | cut -d' ' -f2)
  angle=$("$segfill" analyze "$job" --repose-angle --json | jq .angle_deg)
  echo "target alpha $alpha seed $seed: job $job, angle $angle deg"
  angles+=("$angle")
done
read -r mean se < <(printf '%s\n' "${angles[@]}" | python3 -c '
import statistics, sys
a = [float(x) for x in sys.stdin]
print(statistics.mean(a), statistics.stdev(a) / len(a) ** 0.5)')
echo "measured: $mean ± $se deg (mean and standard error over ${#angles[@]} target seeds)"

# the fit, as a lab would run it with that measurement
"$segfill" calibrate --angle "$mean" --angle-sd "$se" --seeds "$seeds" \
    --name recovery --out "$out/fit" || true
end=$(date +%s)

python3 - "$out/fit/calibration.json" "$alpha" <<'PY'
import json, math, sys
record = json.load(open(sys.argv[1]))
target = float(sys.argv[2])
fit = record["fit"]
miss = math.log10(fit["value"]) - math.log10(target)
runs = sum(len(p["runs"]) for p in record["points"])
print(f"recovered alpha {fit['value']:.3g} (1 sd {fit['value_low']:.3g} - {fit['value_high']:.3g}), "
      f"status {fit['status']}; target {target:.3g}")
print(f"log10 miss {miss:+.3f}; fit's sd {fit['coordinate_sd']:.3f}, "
      f"one heap's seed spread {fit['seed_spread_coordinate']:.3f} decades; "
      f"slope {fit['slope_deg_per_coordinate']:.2f} ± {fit['slope_se']:.2f} deg per decade; "
      f"{runs} runs in the fit")
# the fit's sd is the seeds' scatter (the fit's and the target's) through the slope
sigmas = abs(miss) / fit["coordinate_sd"]
print(f"recovered within {sigmas:.2f} of the fit's sd:",
      "yes (within 2 sd)" if sigmas <= 2 else "NO (beyond 2 sd)")
PY
echo "wall time $((end - start)) s (target and fit, $workers worker(s), one thread each)"
