#!/bin/sh
# A consistent backup of segfill's database, safe while segfilld runs:
# `segfilld backup` (SQLite VACUUM INTO, never a copy of the live file) into
# OUT/segfill-YYYYmmdd-HHMMSS.db, then PRAGMA integrity_check on the copy;
# keeps the newest KEEP backups. The beds (DATA_DIR/beds/SHA256.csv, written
# once and never changed) are copied with --beds, the runs' files
# (DATA_DIR/results/job-N/, written once when the job completes) with --results.
#
#   segfill-backup.sh --db /var/lib/segfill/segfill.db --out /var/backups/segfill \
#                     [--keep 14] [--beds /var/lib/segfill/beds]
#                     [--results /var/lib/segfill/results] [--segfilld PATH]
set -eu

db=/var/lib/segfill/segfill.db
out=/var/backups/segfill
keep=14
beds=""
results=""
segfilld=${SEGFILLD:-}
while [ $# -gt 0 ]; do
  case "$1" in
    --db) db=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --keep) keep=$2; shift 2 ;;
    --beds) beds=$2; shift 2 ;;
    --results) results=$2; shift 2 ;;
    --segfilld) segfilld=$2; shift 2 ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    *) echo "segfill-backup: unexpected argument $1" >&2; exit 2 ;;
  esac
done
if [ -z "$segfilld" ]; then
  segfilld=$(command -v segfilld || echo /usr/local/bin/segfilld)
fi
if [ ! -f "$db" ]; then
  # segfilld backup would create an empty database here
  echo "segfill-backup: no database at $db" >&2
  exit 1
fi

mkdir -p "$out"
stamp=$(date -u +%Y%m%d-%H%M%S)
target="$out/segfill-$stamp.db"
tmp="$out/.segfill-$stamp.db.partial"
rm -f "$tmp"
"$segfilld" backup --db "$db" "$tmp"
check=$(sqlite3 -readonly "$tmp" 'PRAGMA integrity_check;')
if [ "$check" != "ok" ]; then
  echo "segfill-backup: integrity_check of $tmp failed: $check" >&2
  exit 1
fi
jobs=$(sqlite3 -readonly "$tmp" 'SELECT count(*) FROM jobs;')
mv "$tmp" "$target"
echo "segfill-backup: $db -> $target ($jobs jobs, integrity ok)"

if [ -n "$beds" ] && [ -d "$beds" ]; then
  mkdir -p "$out/beds"
  # content-addressed files: copy the new ones only
  find "$beds" -maxdepth 1 -type f -name '*.csv' -exec cp -n {} "$out/beds/" \;
fi
if [ -n "$results" ] && [ -d "$results" ]; then
  mkdir -p "$out/results"
  # whole job folders only (a folder appears by one rename), each copied once
  find "$results" -mindepth 1 -maxdepth 1 -type d -name 'job-*' ! -name '*.tmp' | while read -r job; do
    name=$(basename "$job")
    if [ ! -e "$out/results/$name" ]; then
      rm -rf "$out/results/.$name.partial"
      cp -r "$job" "$out/results/.$name.partial"
      mv "$out/results/.$name.partial" "$out/results/$name"
    fi
  done
fi

# keep the newest $keep backups
ls -1 "$out"/segfill-*.db 2>/dev/null | sort -r | tail -n +"$((keep + 1))" | while read -r old; do
  rm -f "$old"
done
