#!/bin/sh
# The main job: start segfilld on an embedded database under a local data
# folder, submit a scene through the CLI with progress, print its
# segregation result, stop the daemon.
#
#   deploy/demo.sh [SCENE.json]      (BUILD=build-dir, SEGFILL_DATA=.segfill)
set -eu
BUILD=${BUILD:-build}
SCENE=${1:-scenes/demo.json}
DATA=${SEGFILL_DATA:-.segfill}
mkdir -p "$DATA"
rm -f "$DATA/port"
"$BUILD/server/segfilld" serve --data-dir "$DATA" --listen 127.0.0.1:0 \
  --port-file "$DATA/port" 2>>"$DATA/segfilld.log" &
PID=$!
trap 'kill -TERM $PID 2>/dev/null || true; wait $PID 2>/dev/null || true' EXIT
i=0
while [ ! -s "$DATA/port" ]; do
  i=$((i + 1))
  if [ $i -gt 200 ] || ! kill -0 $PID 2>/dev/null; then
    echo "segfilld did not start; see $DATA/segfilld.log" >&2
    exit 1
  fi
  sleep 0.05
done
SEGFILL_SERVER=127.0.0.1:$(cat "$DATA/port")
export SEGFILL_SERVER
echo "segfilld on $SEGFILL_SERVER, database $DATA/segfill.db"
"$BUILD/client/segfill" submit "$SCENE" --wait
