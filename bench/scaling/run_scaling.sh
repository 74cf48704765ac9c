#!/usr/bin/env bash
# Scaling of the engine's cost per particle-step (issue 6, "Scaling"):
#   [BUILD=build] [STEPS=2000] [REPS=2] [GROUPS_RUN="size ratio"] [COMMIT=label] bench/scaling/run_scaling.sh
# 1. particle count: beds of 5k-200k spheres (4-8 mm) made from the cached
#    20,000-sphere settled bed (0.1 x 0.1 m): larger ones by mirrored tiling
#    (bench_settled_bed --tiles NX NY; a mirrored seam is the wall it
#    replaces, so the copies stay at rest), smaller ones by cropping
#    (--crop F) and settling the cropped bed again for 0.3 s (cached): a
#    cropped bed loses the lateral support of the particles cut away and
#    slumps (contacts per particle fall from 2.4 to 0.3-0.7 within 2,000
#    steps, 15 rebuilds), so it cannot be timed as cut;
# 2. size ratio 2:1, 5:1, 10:1 at 10,000 spheres, diameters uniform in
#    [4 mm, d_max], each bed poured and settled once (cached) in a column
#    whose width gives a bed about 0.2 m high.
# Every case runs on one thread under nice -n -20, REPS passes over all cases
# back to back; OUT (default bench/scaling/scaling.csv) gets one row per run,
# and the figure goes beside it as OUT with .svg (the plot and the tables
# keep the faster of each case). Steal (1/100 s, /proc/stat) and
# the load average are recorded per run.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$PWD
BUILD=${BUILD:-build}
STEPS=${STEPS:-2000}
REPS=${REPS:-2}
GROUPS_RUN=${GROUPS_RUN:-"size ratio"}  # "size", "ratio" or both
OUT=${OUT:-$root/bench/scaling/scaling.csv}
bin=$root/$BUILD/bench/bench_settled_bed
mkdir -p "$BUILD/bench-data"
cd "$BUILD/bench-data"

# the cached beds (minutes each when missing)
[ -f settled_bed_20000.csv ] || "$bin" --particles 20000 --steps 10 --threads 2
ratio_bed() {  # particles d_max width: pours and settles the bed unless cached
  "$bin" --particles "$1" --dmax "$2" --width "$3" --steps 1 --threads 2 >/dev/null
}
crop_bed() {  # F: the cropped bed, settled again for 30,000 steps, unless cached
  [ -f "settled_bed_20000_c$1_resettled.csv" ] ||
    "$bin" --crop "$1" --steps 30000 --threads 2 --write-bed "settled_bed_20000_c$1_resettled.csv" >&2
}
if [[ " $GROUPS_RUN " == *" size "* ]]; then
  crop_bed 0.528
  crop_bed 0.735
fi
if [[ " $GROUPS_RUN " == *" ratio "* ]]; then
  ratio_bed 10000 0.008 0.1025
  ratio_bed 10000 0.020 0.33
  ratio_bed 10000 0.040 0.88
fi

# group label args...
cases=(
  "size n5k --bed settled_bed_20000_c0.528_resettled.csv --width 0.0528"
  "size n10k --bed settled_bed_20000_c0.735_resettled.csv --width 0.0735"
  "size n20k --particles 20000"
  "size n40k --tiles 2 1"
  "size n80k --tiles 2 2"
  "size n200k --tiles 5 2"
  "ratio r2 --particles 10000 --dmax 0.008 --width 0.1025"
  "ratio r5 --particles 10000 --dmax 0.020 --width 0.33"
  "ratio r10 --particles 10000 --dmax 0.040 --width 0.88"
)
steal() { awk '/^cpu /{print $9}' /proc/stat; }
# COMMIT: the label of a binary built elsewhere (BUILD holding another commit's)
commit=${COMMIT:-$(git -C "$root" rev-parse --short HEAD)$(git -C "$root" diff --quiet HEAD -- engine || echo "+engine-dirty")}
[ -f "$OUT" ] || echo "group,label,rep,particles,d_min_mm,d_max_mm,box_x_m,box_y_m,steps,wall_s,ns_per_particle_step,ns_per_contact_step,candidate_pairs_per_particle,contacts_per_particle,wall_contacts_per_particle,rebuilds,mean_ke_J,steal_cs,load1_before,load1_after,commit" >"$OUT"
for rep in $(seq 1 "$REPS"); do
  for c in "${cases[@]}"; do
    read -r group label args <<<"$c"
    [[ " $GROUPS_RUN " == *" $group "* ]] || continue
    load0=$(cut -d' ' -f1 /proc/loadavg)
    s0=$(steal)
    # shellcheck disable=SC2086
    line=$(nice -n -20 "$bin" --threads 1 --steps "$STEPS" --label "$label" $args | head -1)
    s1=$(steal)
    load1=$(cut -d' ' -f1 /proc/loadavg)
    echo "$line steal_cs $((s1 - s0)) load $load0 $load1" >&2
    # key value pairs of the result line
    get() { awk -v k="$1" '{for (i = 1; i < NF; ++i) if ($i == k) {print $(i + 1); exit}}' <<<"$line"; }
    dmm=$(awk '{for (i = 1; i < NF; ++i) if ($i == "d_mm") {print $(i + 1) "," $(i + 2); exit}}' <<<"$line")
    box=$(awk '{for (i = 1; i < NF; ++i) if ($i == "box") {print $(i + 1) "," $(i + 2); exit}}' <<<"$line")
    echo "$group,$label,$rep,$(get particles),$dmm,$box,$STEPS,$(get wall),$(get ns_per_particle_step),$(get ns_per_contact_step),$(get candidate_pairs_per_particle),$(get contacts_per_particle),$(get wall_contacts_per_particle),$(get rebuilds),$(get mean_ke),$((s1 - s0)),$load0,$load1,$commit" >>"$OUT"
  done
done
python3 "$root/bench/scaling/plot_scaling.py" "$OUT" "${OUT%.csv}.svg"
