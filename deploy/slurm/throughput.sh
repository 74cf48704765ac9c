#!/usr/bin/env bash
# Throughput of one segfilld: N small jobs (200 particles, 60,000 steps,
# different seeds) through the local executor or through Slurm, timed from
# the first submission to the last result. docs/scaling.md has the figures.
#
#   deploy/slurm/throughput.sh BUILD local N [WORKERS]   # WORKERS jobs at once (default 2)
#   deploy/slurm/throughput.sh BUILD slurm N [WORKERS]   # WORKERS Slurm jobs in flight (default N)
#
# For slurm, SLURM_CONF (or /etc/slurm) must name a running cluster, e.g.
# eval "$(deploy/slurm/single-node-cluster.sh start)". Prints one line:
# executor, jobs, wall s, jobs/hour, CPU steal % during the run.
set -euo pipefail
build=${1:?BUILD dir}
executor=${2:?local or slurm}
n=${3:?number of jobs}
workers=${4:-}
here=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d /tmp/segfill-throughput.XXXXXX)
trap 'kill "$daemon" 2>/dev/null || true; wait "$daemon" 2>/dev/null || true' EXIT

/usr/bin/python3 - "$here/scenes/demo-glass-beads.json" "$work" "$n" <<'PY'
import json, sys
base, out, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
scene = json.load(open(base))
scene["chute"]["particle_count"] = 200
scene["numerics"].update({"time_step": 25e-6, "end": {"max_time": 1.5}})
for k in range(n):
    scene["numerics"]["seed"] = 1000 + k
    scene["name"] = f"throughput-{k}"
    json.dump(scene, open(f"{out}/scene-{k}.json", "w"))
PY

flags=(--db "$work/segfill.db" --data-dir "$work/data" --listen 127.0.0.1:0
  --port-file "$work/port" --calibrate 0 --threads-per-job 1)
if [ "$executor" = slurm ]; then
  flags+=(--executor slurm --workers "${workers:-$n}" --slurm-cpus-per-task 1
    --slurm-poll-interval 1 --checkpoint-interval 30)
else
  flags+=(--workers "${workers:-2}")
fi
"$build/server/segfilld" serve "${flags[@]}" 2> "$work/daemon.log" &
daemon=$!
for _ in $(seq 100); do [ -s "$work/port" ] && break; sleep 0.1; done
export SEGFILL_SERVER=127.0.0.1:$(cat "$work/port")

steal() { awk '/^cpu / {print $9}' /proc/stat; }
s0=$(steal)
t0=$(date +%s.%N)
"$build/client/segfill" submit "$work"/scene-*.json --force --wait --quiet > "$work/results.txt"
t1=$(date +%s.%N)
s1=$(steal)
done_jobs=$(sqlite3 -readonly "$work/segfill.db" "SELECT count(*) FROM jobs WHERE state = 'completed';")
[ "$done_jobs" -eq "$n" ] || { echo "only $done_jobs of $n jobs completed; see $work" >&2; exit 1; }
awk -v e="$executor" -v n="$n" -v t0="$t0" -v t1="$t1" -v s0="$s0" -v s1="$s1" -v c="$(nproc)" \
  'BEGIN { w = t1 - t0; printf "%s: %d jobs in %.1f s wall = %.0f jobs/hour (steal %.1f %% of wall x cores)\n",
           e, n, w, 3600 * n / w, 100 * (s1 - s0) / 100 / (w * c) }'
if [ "$executor" = slurm ]; then
  sqlite3 -readonly "$work/segfill.db" "SELECT 'slurm jobs: ' || count(*) || ', daemon-seen run time per job ' ||
    round(avg((julianday(ended_at) - julianday(started_at)) * 86400), 2) || ' s, queue wait ' ||
    round(avg((julianday(started_at) - julianday(submitted_at)) * 86400), 2) || ' s' FROM slurm_jobs;"
fi
rm -rf "$work"
