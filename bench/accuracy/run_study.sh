#!/bin/sh
# The accuracy/cost study of docs/accuracy-cost.md in one command:
#   bench/accuracy/run_study.sh [BUILD_DIR]
# runs the grid (study.py; JOBS=2 runs side by side, STUDY_STIFF=0 leaves out
# stiffness 1/10), then writes the table and the plot (analyze.py) into
# bench/accuracy/out/. Reruns reuse finished runs.
set -e
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../../build}
export SEGFILLD=${SEGFILLD:-$build/server/segfilld}
python3 "$here/study.py"
python3 "$here/analyze.py" "${STUDY_OUT:-$here/out}"
