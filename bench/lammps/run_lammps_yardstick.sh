#!/usr/bin/env bash
# The engine yardstick against LAMMPS GRANULAR on the same machine, in one
# run: issue 6 sets the one-thread bar at twice what LAMMPS does on this bed,
# and machines here differ and drift, so only the ratio measured side by side
# means anything (bench/RESULTS.md, "Against LAMMPS").
#   bench/lammps/run_lammps_yardstick.sh [BUILD=build] [STEPS=2000] [REPS=2] [PAIRED=0]
# Installs Debian's lammps (GRANULAR package, OpenMPI) when lmp is missing.
# Each repetition alternates the engines; one line per run:
#   engine VARIANT threads T particle_steps_per_s X
# "-no-ledger" variants run without the energy ledger (output.energy_balance
# false): LAMMPS keeps no such account, so they compute what LAMMPS computes.
# PAIRED=1 runs the one-thread bar instead with both engines at the same
# moment, segfill on one vCPU and LAMMPS granular_sds on the other, then the
# other way round (with and without the ledger): this host's speed drifts by
# a quarter within minutes and one vCPU at times runs a quarter slower, so
# read the bar as the geometric mean of the two placements' ratios, printed
# as one "ratio" line per placement pair:
#   paired VARIANT rep R segfill_cpu C segfill X lammps Y ratio X/Y
#   ratio VARIANT rep R geometric_mean G
# PINNED=1 runs the one-thread bar with each engine alone on vCPU 1, segfill
# then LAMMPS granular_sds, REPS times: on a quiet host the better reading,
# since paired runs share the last-level cache and memory, which favours
# the engine with the smaller footprint (bench/RESULTS.md, "Against
# LAMMPS GRANULAR"). One line per repetition:
#   pinned VARIANT rep R segfill X lammps Y ratio X/Y
# LIKE=1 runs the like-for-like comparison against LAMMPS built for this CPU
# (bench/lammps/build_native_lammps.sh, built and cached on first use), each
# engine alone on vCPU 1, alternated, REPS rounds of three pairs with the
# energy ledger on (the engine's default) and the same three without it:
#   no rolling resistance on both sides (--rolling none / granular_none),
#   a spring rolling model on both (the engine's EPSD / rolling sds),
#   the paper's law against LAMMPS's nearest (sds: not the same physics),
# and Debian's packaged lmp on the spring pair as a fourth line:
#   like PAIR ledger L rep R segfill X lammps_native Y ratio X/Y
#   debian PAIR rep R lammps_debian Y native_over_debian Z
# then per pair the median ratio over the rounds:
#   median PAIR ledger L ratio M
# LIKE=1 THREADS=2 runs the same on two: the engine on two threads against
# LAMMPS built for this CPU with MPI (build_native_lammps.sh MPI=1, Debian's
# OpenMPI) on two ranks bound to a core each, and Debian's lmp on two ranks
# as the fourth line; "like" and "median" lines then read "like2", "median2".
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${BUILD:-build}
STEPS=${STEPS:-2000}
REPS=${REPS:-2}
root=$PWD
bench=$root/$BUILD/bench/bench_settled_bed
[[ -x $bench ]] || { echo "no $bench: run scripts/build.sh first" >&2; exit 1; }
if ! command -v lmp >/dev/null; then
  sudo_cmd=""
  [[ $(id -u) -eq 0 ]] || sudo_cmd=sudo
  $sudo_cmd env DEBIAN_FRONTEND=noninteractive apt-get install -y -q lammps >/dev/null
fi

data_dir=$root/$BUILD/bench-data
mkdir -p "$data_dir"
bed=$data_dir/settled_bed_20000.csv
# the cached bed the yardstick runs on (poured and settled once, minutes)
[[ -f $bed ]] || (cd "$data_dir" && "$bench" --particles 20000 --threads 2 --steps 1 >/dev/null)
lammps_data=$data_dir/settled_bed_20000.lammps.data
python3 bench/lammps/bed_to_lammps_data.py "$bed" 2650 "$lammps_data"

rate_of() { grep -o 'particle_steps_per_s [0-9.e+]*' | cut -d' ' -f2; }  # of stdin
ours() {  # VARIANT THREADS [bench flags]
  local variant=$1 threads=$2
  shift 2
  local rate pin=()
  [[ -z ${CPU:-} ]] || pin=(taskset -c "$CPU")
  rate=$(cd "$data_dir" && "${pin[@]}" "$bench" --particles 20000 --threads "$threads" \
    --steps "$STEPS" --bed "$bed" "$@" | rate_of)
  echo "segfill $variant threads $threads particle_steps_per_s $rate"
}
lammps() {  # MODEL PROCS (LMP: the binary, default lmp)
  local model=$1 procs=$2 log
  log=$(mktemp)
  local binary=${LMP:-lmp}
  local launch=("$binary")
  [[ -z ${CPU:-} ]] || launch=(taskset -c "$CPU" "$binary")
  if ((procs > 1)); then
    launch=(env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
      mpirun -np "$procs" --bind-to "${BIND:-none}" "$binary")
  fi
  (cd bench/lammps && "${launch[@]}" -in bed.in -var data "$lammps_data" -var steps "$STEPS" \
    -var model "$model" -log "$log" -screen none)
  # "Loop time of T on P procs for S steps with N atoms"
  awk -v model="$model" -v procs="$procs" '/^Loop time of/ {
        printf "lammps %s threads %d particle_steps_per_s %.4g\n", model, procs, $9 * $12 / $4 }' "$log"
  rm -f "$log"
}

if [[ ${LIKE:-0} == 1 ]]; then
  THREADS=${THREADS:-1}
  # one thread: each engine alone on vCPU 1; two: the engine's threads and
  # LAMMPS's ranks on both vCPUs
  like=like cpu=1 mpi=0
  if ((THREADS > 1)); then like=like$THREADS cpu="" mpi=1; fi
  native=$(MPI=$mpi bench/lammps/build_native_lammps.sh | tail -1)
  declare -A like_ratios
  pairs=(none:none:granular_none spring:epsd:granular_sds paper:paper:granular_sds)
  for ((rep = 1; rep <= REPS; ++rep)); do
    for entry in "${pairs[@]}"; do
      IFS=: read -r pair rolling model <<<"$entry"
      for ledger in 1 0; do
        x=$(CPU=$cpu ours "$pair" "$THREADS" --rolling "$rolling" --energy-balance "$ledger" |
          rate_of)
        y=$(CPU=$cpu BIND=core LMP=$native lammps "$model" "$THREADS" | rate_of)
        r=$(awk -v x="$x" -v y="$y" 'BEGIN { printf "%.3f", x / y }')
        like_ratios[$pair:$ledger]+="$r "
        echo "$like $pair ledger $ledger rep $rep segfill $x lammps_native $y ratio $r"
        if [[ $pair == spring && $ledger == 1 ]]; then
          d=$(CPU=$cpu BIND=core lammps "$model" "$THREADS" | rate_of)
          awk -v p="$pair" -v r="$rep" -v d="$d" -v y="$y" \
            'BEGIN { printf "debian %s rep %d lammps_debian %s native_over_debian %.3f\n", p, r, d, y / d }'
        fi
      done
    done
  done
  for entry in "${pairs[@]}"; do
    pair=${entry%%:*}
    for ledger in 1 0; do
      # shellcheck disable=SC2086
      printf "%s\n" ${like_ratios[$pair:$ledger]} | sort -g |
        awk -v p="$pair" -v l="$ledger" -v t="${like#like}" '{ v[NR] = $1 } END {
          m = NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2
          printf "median%s %s ledger %d ratio %.3f\n", t, p, l, m }'
    done
  done
  exit 0
fi

if [[ ${PINNED:-0} == 1 ]]; then
  for ((rep = 1; rep <= REPS; ++rep)); do
    for variant in paper-rolling paper-rolling-no-ledger; do
      flags=()
      [[ $variant == paper-rolling ]] || flags=(--energy-balance 0)
      x=$(CPU=1 ours "$variant" 1 "${flags[@]}" | rate_of)
      y=$(CPU=1 lammps granular_sds 1 | rate_of)
      awk -v v="$variant" -v r="$rep" -v x="$x" -v y="$y" \
        'BEGIN { printf "pinned %s rep %d segfill %s lammps %s ratio %.3f\n", v, r, x, y, x / y }'
    done
  done
  exit 0
fi

if [[ ${PAIRED:-0} == 1 ]]; then
  out_ours=$(mktemp) out_lammps=$(mktemp)
  trap 'rm -f "$out_ours" "$out_lammps"' EXIT
  for ((rep = 1; rep <= REPS; ++rep)); do
    for variant in paper-rolling paper-rolling-no-ledger; do
      flags=()
      [[ $variant == paper-rolling ]] || flags=(--energy-balance 0)
      ratios=()
      for cpu in 0 1; do
        CPU=$cpu ours "$variant" 1 "${flags[@]}" >"$out_ours" &
        CPU=$((1 - cpu)) lammps granular_sds 1 >"$out_lammps" &
        wait
        x=$(rate_of <"$out_ours") y=$(rate_of <"$out_lammps")
        ratio=$(awk -v x="$x" -v y="$y" 'BEGIN { printf "%.3f", x / y }')
        ratios+=("$ratio")
        echo "paired $variant rep $rep segfill_cpu $cpu segfill $x lammps $y ratio $ratio"
      done
      awk -v v="$variant" -v r="$rep" -v a="${ratios[0]}" -v b="${ratios[1]}" \
        'BEGIN { printf "ratio %s rep %d geometric_mean %.3f\n", v, r, sqrt(a * b) }'
    done
  done
  exit 0
fi

for ((rep = 1; rep <= REPS; ++rep)); do
  ours paper-rolling 1
  lammps granular_sds 1
  ours paper-rolling-no-ledger 1 --energy-balance 0
  ours epsd-rolling 1 --rolling epsd
  ours no-rolling 1 --rolling none
  lammps granular_none 1
  lammps hertz_history 1
  ours paper-rolling 2
  lammps granular_sds 2
  ours paper-rolling-no-ledger 2 --energy-balance 0
done
