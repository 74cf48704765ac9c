#!/usr/bin/env bash
# Configures and builds everything into ${BUILD:-build} (Release, warnings
# are errors).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DSEGFILL_WERROR=ON >/dev/null
cmake --build "$BUILD" -j"$(nproc)"
