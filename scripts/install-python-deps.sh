#!/bin/sh
# Debian 12 packages for the Python client (client/python), its examples and
# tests, the deployment tests (deploy/) and the web page's browser tests
# (tests/web: headless chromium through chromedriver and selenium):
# idempotent, run as root (or via sudo). Everything runs under /usr/bin/python3, which sees these packages.
set -eu

PACKAGES="
  python3
  python3-grpcio
  python3-protobuf
  python3-numpy
  python3-scipy
  python3-optuna
  python3-matplotlib
  python3-pytest
  python3-pandas
  python3-venv
  python3-pip
  python3-setuptools
  python3-wheel
  protobuf-compiler
  protobuf-compiler-grpc
  openssl
  sqlite3
  systemd
  chromium
  chromium-driver
  python3-selenium
"

missing=""
for p in $PACKAGES; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing="$missing $p"
  fi
done

if [ -z "$missing" ]; then
  echo "install-python-deps: all packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-python-deps: installing$missing"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
# shellcheck disable=SC2086
$SUDO apt-get install -y -q --no-install-recommends $missing
