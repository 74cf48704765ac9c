#!/usr/bin/env bash
# Installs what segfill needs on Debian 12 (build tools, libraries, the
# tools the tests drive). Idempotent: installs only what is missing.
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libcli11-dev libeigen3-dev libsqlite3-dev sqlite3 libssl-dev libgtest-dev libgmock-dev libbenchmark-dev
  librsvg2-bin
  libcpp-httplib-dev  # segfilld serve --http: the web page (server/web.h)
  libexpat1-dev  # the engine tests read the VTK files with a real XML parser
  slurm-wlm munge  # the slurm executor's tests run a single-node cluster (deploy/slurm/)
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=""
  [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq "${missing[@]}"
fi
here=$(cd "$(dirname "$0")" && pwd)
if [ -x "$here/install-python-deps.sh" ]; then "$here/install-python-deps.sh"; fi
