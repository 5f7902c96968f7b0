#!/bin/sh
# Configures and builds Ultramesh in ./build (Release with debug info, ccache, 2 jobs).
set -eu
cd "$(dirname "$0")/.."
BUILD_DIR="${BUILD_DIR:-build}"
GEN=""
if command -v ninja >/dev/null 2>&1; then GEN="-G Ninja"; fi
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  cmake -S . -B "$BUILD_DIR" $GEN -DCMAKE_BUILD_TYPE=RelWithDebInfo ${CMAKE_ARGS:-}
fi
cmake --build "$BUILD_DIR" -j"${JOBS:-2}"
