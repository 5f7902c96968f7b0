#!/bin/sh
# Second command of the README: installs what is missing, builds, and runs every test
# (unit, property, regression, cli, gui). Tests that need ../shared/data skip when it is absent.
set -eu
cd "$(dirname "$0")/.."
sh scripts/setup-debian.sh
sh scripts/build.sh
cd "${BUILD_DIR:-build}"
ctest --output-on-failure -j2 --timeout 600 "$@"
