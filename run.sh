#!/usr/bin/env bash
# Sets critter up on a fresh Debian 12 machine and runs it.
#   ./run.sh demo [DIR]   install what is missing, build, run `critter demo -o DIR` (critter-demo)
#   ./run.sh test         install what is missing, build, run every test: the Release build and
#                         an ASan + UBSan build with clang (stopping at the first report) that
#                         also runs the libFuzzer targets for a fixed number of inputs, clang-format
#                         check, the demo's report in headless Chromium (screenshot in
#                         build/artifacts/)
#   ./run.sh build        install what is missing and build build/critter only
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"

packages=(cmake g++ ninja-build libeigen3-dev libcli11-dev nlohmann-json3-dev libfmt-dev
          libgtest-dev libbenchmark-dev clang-format zlib1g-dev
          python3-dev pybind11-dev python3-numpy)
# The test command also runs the Python tests, opens the report in a browser, fuzzes and runs
# critter learn under mpirun.
test_packages=(chromium python3-pytest python3-matplotlib clang libclang-rt-14-dev
               libopenmpi-dev openmpi-bin)
jobs=$(nproc 2>/dev/null || echo 2)

install_missing() {
  local missing=()
  for p in "${packages[@]}" "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "run.sh: installing ${missing[*]}" >&2
  local sudo=()
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null; then
      sudo=(sudo)
    else
      echo "run.sh: as root, run: apt-get install -y ${missing[*]}" >&2
      exit 1
    fi
  fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo[@]}" apt-get update -qq
  "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# build DIR [cmake options...]: configure (once) and build.
build() {
  local dir=$1
  shift
  cmake -S . -B "$dir" -G Ninja "$@" >/dev/null
  cmake --build "$dir" -j "$jobs"
}

case "${1:-}" in
  demo)
    install_missing
    build build -DCMAKE_BUILD_TYPE=Release
    build/critter demo -o "${2:-critter-demo}"
    ;;
  test)
    install_missing "${test_packages[@]}"
    build build -DCMAKE_BUILD_TYPE=Release
    (cd build && ctest --output-on-failure -j "$jobs")
    build build-sanitize -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCRITTER_SANITIZE=ON -DCRITTER_FUZZ=ON -DCRITTER_BUILD_BENCHMARKS=OFF \
      -DCRITTER_BUILD_PYTHON=OFF
    (cd build-sanitize && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
      UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ctest --output-on-failure -j "$jobs" \
      -E 'clang_format|report_in_browser|example_consumer')
    ;;
  build)
    install_missing
    build build -DCMAKE_BUILD_TYPE=Release
    ;;
  *)
    echo "usage: ./run.sh demo [DIR] | test | build" >&2
    exit 2
    ;;
esac
