#!/usr/bin/env bash
# fabsim developer entry point. On a fresh Debian 12 machine:
#   ./dev.sh run     install what is missing, build the fabsim program only (Release), simulate
#                    examples/dam_break.json (a re-run replaces the earlier run's outputs)
#   ./dev.sh test    install what is missing, build everything (Release; tests, benchmarks, the Python
#                    module), run the test suite (GoogleTest, the CLI and the Python tests)
# Options (environment): BUILD_DIR (default build), JOBS (default: all cores),
#   FABSIM_SANITIZE=ON for an ASan+UBSan build, OUT (run output folder, default out/dam_break).
set -euo pipefail
cd "$(dirname "$0")"

PACKAGES=(cmake ninja-build g++ pkg-config libopenvdb-dev libimath-dev libboost-dev libtbb-dev
          nlohmann-json3-dev libcli11-dev libpng-dev libgtest-dev libbenchmark-dev libfftw3-dev
          pybind11-dev python3-dev python3-numpy python3-pytest)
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

build() { # build [TARGET]: one target (e.g. fabsim), or everything
  # The Python module and its test use Debian's python3 (the one python3-numpy and python3-pytest
  # install into), not whichever python3 comes first on the path.
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DFABSIM_SANITIZE="${FABSIM_SANITIZE:-OFF}" \
        -DPython3_EXECUTABLE=/usr/bin/python3 > /dev/null
  cmake --build "$BUILD_DIR" -j "$JOBS" ${1:+--target "$1"}
}

case "${1:-}" in
  run)
    install_missing
    build fabsim
    out=${OUT:-out/dam_break}
    "$BUILD_DIR/fabsim" run examples/dam_break.json --out "$out" --overwrite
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
