#!/usr/bin/env bash
# Install, build and run every test suite (engine, analysis, validation,
# stability, server, client). What CI runs.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
BUILD=${BUILD:-build}
# ctest runs two suites at once, each may run two OpenMP threads: passive
# waiting keeps an oversubscribed barrier from spinning away a core
export OMP_WAIT_POLICY=PASSIVE
ctest --test-dir "$BUILD" -j"$(nproc)" --output-on-failure --timeout 600
