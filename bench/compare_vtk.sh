#!/usr/bin/env bash
# Side by side: VTK 9.1's CPU ray casters, then fracvol's ray caster, on the
# same 256^3 Julia lattice, view, transfer function and shading (see
# bench/README.md), fracvol once per CPU target of the ISA matrix that this
# machine can execute (TARGETS, default "native haswell x86-64"; a target the
# CPU cannot run is reported as not run). Run on an otherwise idle machine:
# both use every core.
#   bash bench/compare_vtk.sh [BUILD_DIR]     (default: build)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
shared=$root/../shared/bench/vtk
[ -d "$shared" ] || { echo "compare_vtk: $shared not found (the shared/ folder beside the checkout)" >&2; exit 2; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
source "$root/bench/targets.sh"
echo "== VTK 9.1 vtkFixedPointVolumeRayCastMapper, 2 threads, 512x512, median of 10 frames"
MAPPERS="fixed" bash "$shared/run.sh" "$out" 2>&1 | grep -E "^julia_256" | cut -c1-100
for target in ${TARGETS:-native haswell x86-64}; do
  if ! target_env "$target"; then echo "== fracvol, target $target: not run ($target_why)"; continue; fi
  echo "== fracvol (OpenCL), target $target, same lattice and camera path"
  env "${target_vars[@]}" "$build/bench/raycast_bench" --benchmark_filter="n:256" 2>/dev/null | grep -E "BM_Raycast" | cut -c1-150
done
