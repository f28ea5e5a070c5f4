#!/usr/bin/env bash
# Sets up (tools/setup.sh), then runs every test on the CPU target PoCL picks
# for this host, then the OpenCL-labelled tests again for each other target of
# the ISA matrix that this CPU can execute (tools/isa_matrix.sh). The OpenCL
# tests need a device: without one they fail, they are never skipped.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
echo "OpenCL devices:"; clinfo -l || true
build=$PWD/build
cd "$build"
# --no-tests=error: a build that registered no test is a failure, not a pass
ctest --output-on-failure --no-tests=error -j"$(nproc)" --timeout 600
cd ..
bash tools/isa_matrix.sh "$build"
