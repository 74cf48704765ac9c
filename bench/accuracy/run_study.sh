#!/bin/sh
# The accuracy/cost study of docs/accuracy-cost.md in one command:
#   bench/accuracy/run_study.sh [BUILD_DIR]
# probes every candidate run for its time step, predicts its CPU time, runs
# what fits STUDY_CPU_BUDGET (CPU s, default 3300) and STUDY_DEADLINE (HH:MM
# UTC) one at a time (JOBS=1, the default) cheapest first (study.py), then
# writes the table and the plot (analyze.py) into bench/accuracy/out/.
# STUDY_DRY=1 prints the plan only. Reruns reuse finished runs.
set -e
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../../build}
export SEGFILLD=${SEGFILLD:-$build/server/segfilld}
python3 "$here/study.py"
[ "${STUDY_DRY:-0}" = 1 ] || python3 "$here/analyze.py" "${STUDY_OUT:-$here/out}"
