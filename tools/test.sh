#!/usr/bin/env bash
# Sets up (tools/setup.sh), then runs every test. The OpenCL tests need a
# device: without one they fail, they are never skipped.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
echo "OpenCL devices:"; clinfo -l || true
cd build
ctest --output-on-failure -j"$(nproc)" --timeout 600
