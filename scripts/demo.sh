#!/usr/bin/env bash
# The main job, from a fresh Debian 12 machine: install, build, start a local
# segfilld on an embedded SQLite database (.segfill/), submit the demo scene
# through the segfill CLI with progress, print the segregation result, stop.
#   scripts/demo.sh [SCENE.json]   (default scenes/demo-ise-sand.json)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
BUILD=${BUILD:-build} deploy/demo.sh "${1:-scenes/demo-ise-sand.json}"
