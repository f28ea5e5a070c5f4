#!/usr/bin/env bash
# Start-up costs per CPU target (TARGETS, default "native haswell x86-64"):
# the default scene's first render on an empty kernel cache against the same
# render on a warm one (whole process, the extra is what compiling the kernels
# costs), and a tiny render (16x16, 16^3 lattice) on a warm cache, median of 5
# whole processes, beside `fracvol devices`.
#   bash bench/startup.sh [BUILD_DIR]     (default: build)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
fracvol=$build/tools/fracvol
source "$root/bench/targets.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
seconds() {  # wall seconds of one command
  local t0 t1
  t0=$(date +%s.%N); "$@" >/dev/null 2>&1; t1=$(date +%s.%N)
  echo "$t1 - $t0" | bc -l | xargs printf "%.3f"
}
median5() {
  local runs=() i
  for i in 1 2 3 4 5; do runs+=("$(seconds "$@")"); done
  printf "%s\n" "${runs[@]}" | sort -n | sed -n 3p
}
for target in ${TARGETS:-native haswell x86-64}; do
  if ! TARGET_CACHE_ROOT=$work target_env "$target"; then echo "$target: not run ($target_why)"; continue; fi
  cache=$work/$target
  rm -rf "$cache"; mkdir -p "$cache"
  cold=$(seconds env "${target_vars[@]}" "$fracvol" render -q -o "$work/a.png")
  warm=$(seconds env "${target_vars[@]}" "$fracvol" render -q -o "$work/a.png")
  tiny=$(median5 env "${target_vars[@]}" "$fracvol" render -q --set 'lattice.dims=[16,16,16]' --width 16 --height 16 -o "$work/t.png")
  devices=$(median5 env "${target_vars[@]}" "$fracvol" devices)
  path=$(env "${target_vars[@]}" "$fracvol" devices | sed -n 's/.*kernel path: //p' | head -1)
  echo "$target (kernel path $path): default scene cold cache $cold s, warm $warm s (extra $(echo "$cold - $warm" | bc -l | xargs printf "%.2f") s); tiny render $tiny s, devices $devices s"
done
