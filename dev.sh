#!/usr/bin/env bash
# fabsim developer entry point. On a fresh Debian 12 machine:
#   ./dev.sh run     install what is missing, build (Release), simulate examples/dam_break.json
#   ./dev.sh test    install what is missing, build (Release), run the whole test suite
# Options (environment): BUILD_DIR (default build), JOBS (default: all cores),
#   FABSIM_SANITIZE=ON for an ASan+UBSan build, OUT (run output folder, default out/dam_break).
set -euo pipefail
cd "$(dirname "$0")"

PACKAGES=(cmake ninja-build g++ pkg-config libopenvdb-dev libimath-dev libboost-dev libtbb-dev
          nlohmann-json3-dev libcli11-dev libpng-dev libgtest-dev libbenchmark-dev)
BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-$(nproc)}

install_missing() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "dev.sh: installing ${missing[*]}"
  local sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

build() {
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DFABSIM_SANITIZE="${FABSIM_SANITIZE:-OFF}" > /dev/null
  cmake --build "$BUILD_DIR" -j "$JOBS"
}

case "${1:-}" in
  run)
    install_missing
    build
    out=${OUT:-out/dam_break}
    "$BUILD_DIR/fabsim" run examples/dam_break.json --out "$out"
    ;;
  test)
    install_missing
    build
    ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS"
    ;;
  *)
    echo "usage: ./dev.sh run | test" >&2
    exit 64
    ;;
esac
