#!/usr/bin/env bash
# LAMMPS built as a lab that cares about speed builds it: Debian's own source
# of the packaged version, GRANULAR only, -O3 -march=native and the engine's
# math flags (-fno-math-errno -fno-trapping-math -ffp-contract=off), serial
# (no MPI; with MPI=1 against Debian's OpenMPI headers, for the two-rank
# comparison). Cached: a second call prints the binary's path and returns.
#   bench/lammps/build_native_lammps.sh [OUT=build/lammps-native] [MPI=0]
# Prints the path of the lmp binary.
# Pitfall: with Debian's OpenMPI runtime present but no MPI headers, LAMMPS's
# CMake fails even with BUILD_MPI=off; CMAKE_DISABLE_FIND_PACKAGE_MPI avoids it.
set -euo pipefail
cd "$(dirname "$0")/../.."
MPI=${MPI:-0}
suffix=""
if [[ $MPI == 1 ]]; then suffix=-mpi; fi
OUT=${OUT:-$PWD/build/lammps-native$suffix}
lmp=$OUT/build/lmp
if [[ -x $lmp ]]; then
  echo "$lmp"
  exit 0
fi
sudo_cmd=""
[[ $(id -u) -eq 0 ]] || sudo_cmd=sudo
# the source of the packaged version: a deb-src entry beside Debian's deb one
if ! grep -rqs "^Types:.*deb-src" /etc/apt/sources.list.d/ && ! grep -qs "^deb-src" /etc/apt/sources.list; then
  $sudo_cmd tee /etc/apt/sources.list.d/segfill-deb-src.sources >/dev/null <<'EOF'
Types: deb-src
URIs: http://deb.debian.org/debian
Suites: bookworm
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  $sudo_cmd apt-get update -q >/dev/null
fi
packages=(cmake dpkg-dev)
if [[ $MPI == 1 ]]; then packages+=(libopenmpi-dev); fi
$sudo_cmd env DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${packages[@]}" >/dev/null
mkdir -p "$OUT"
if [[ ! -d $OUT/src ]]; then
  (cd "$OUT" && apt-get source -q lammps >/dev/null 2>&1)
  mv "$OUT"/lammps-*/ "$OUT/src"
fi
flags="-O3 -march=native -fno-math-errno -fno-trapping-math -ffp-contract=off"
mpi_flags=(-D BUILD_MPI=off -D CMAKE_DISABLE_FIND_PACKAGE_MPI=on)
if [[ $MPI == 1 ]]; then mpi_flags=(-D BUILD_MPI=on); fi
cmake -S "$OUT/src/cmake" -B "$OUT/build" -D CMAKE_BUILD_TYPE=Release \
  -D CMAKE_CXX_FLAGS_RELEASE="$flags" -D CMAKE_C_FLAGS_RELEASE="$flags" \
  -D PKG_GRANULAR=on -D BUILD_OMP=off -D BUILD_SHARED_LIBS=off -D LAMMPS_EXCEPTIONS=off \
  -D PKG_KSPACE=off -D WITH_JPEG=off -D WITH_PNG=off -D WITH_FFMPEG=off -D WITH_GZIP=off \
  "${mpi_flags[@]}" >"$OUT/configure.log" 2>&1 ||
  { tail -20 "$OUT/configure.log" >&2; exit 1; }
cmake --build "$OUT/build" -j "$(nproc)" >"$OUT/build.log" 2>&1 || { tail -20 "$OUT/build.log" >&2; exit 1; }
echo "$lmp"
