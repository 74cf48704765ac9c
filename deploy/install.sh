#!/bin/sh
# Installs segfilld as a systemd service (run as root; idempotent):
#   deploy/install.sh BUILD_DIR
# - the system user and group "segfill" (no login, home /var/lib/segfill)
# - /usr/local/bin/segfilld and /usr/local/bin/segfill from BUILD_DIR
# - /etc/segfill/segfilld.conf (kept if present; the new example goes to
#   segfilld.conf.example)
# - /usr/local/lib/segfill/segfill-backup.sh, /var/backups/segfill
# - /etc/systemd/system/segfilld.service, segfill-backup.{service,timer}
# Then: systemctl daemon-reload; systemctl enable --now segfilld segfill-backup.timer
# DESTDIR=/some/root installs below that root and skips useradd and chown.
set -eu

build=${1:?usage: deploy/install.sh BUILD_DIR}
here=$(cd "$(dirname "$0")" && pwd)
root=${DESTDIR:-}

for f in "$build/server/segfilld" "$build/client/segfill"; do
  [ -x "$f" ] || { echo "install: no $f (cmake --build $build --target segfilld segfill)" >&2; exit 1; }
done

if [ -z "$root" ]; then
  if ! getent group segfill >/dev/null; then groupadd --system segfill; fi
  if ! getent passwd segfill >/dev/null; then
    useradd --system --gid segfill --home-dir /var/lib/segfill --no-create-home \
      --shell /usr/sbin/nologin --comment "segfill filling service" segfill
  fi
fi

install -d "$root/usr/local/bin" "$root/usr/local/lib/segfill" "$root/etc/systemd/system" \
  "$root/usr/local/share/doc/segfill"
install -m 0755 "$build/server/segfilld" "$build/client/segfill" "$root/usr/local/bin/"
install -m 0755 "$here/segfill-backup.sh" "$root/usr/local/lib/segfill/"
install -m 0644 "$here/segfilld.service" "$here/segfill-backup.service" "$here/segfill-backup.timer" \
  "$root/etc/systemd/system/"
install -m 0644 "$here/../docs/operations.md" "$root/usr/local/share/doc/segfill/"
install -d -m 0750 "$root/etc/segfill" "$root/etc/segfill/tls" "$root/var/lib/segfill" \
  "$root/var/backups/segfill"
install -m 0640 "$here/segfilld.conf" "$root/etc/segfill/segfilld.conf.example"
[ -f "$root/etc/segfill/segfilld.conf" ] || install -m 0640 "$here/segfilld.conf" "$root/etc/segfill/segfilld.conf"
if [ -z "$root" ]; then
  chown -R root:segfill /etc/segfill
  chown segfill:segfill /var/lib/segfill /var/backups/segfill
fi
echo "install: done; now: systemctl daemon-reload && systemctl enable --now segfilld segfill-backup.timer"
