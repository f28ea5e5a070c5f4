#!/usr/bin/env bash
# Runs the OpenCL-labelled tests (less the command-line suites, below) once for each CPU target of the ISA matrix
# that this host can execute, other than the one PoCL picks by itself (which
# the plain ctest run covers), and prints which targets ran and which could
# not. A target the CPU cannot execute is reported as not run, never as passed.
#   bash tools/isa_matrix.sh [BUILD_DIR]     (default: build)
#
# Debian's PoCL compiles for the CPU named by POCL_LLVM_CPU_NAME only together
# with the kernel library of the same target (POCL_KERNELLIB_NAME); each run
# sets both, and FRACVOL_EXPECT_KERNEL_PATH makes the tests fail if the
# kernels took another path than the target's (tests/kernel_path_test.cpp).
set -uo pipefail
build=$(cd "${1:-build}" && pwd)

flags=" $(grep -m1 '^flags' /proc/cpuinfo 2>/dev/null | cut -d: -f2) "
has() { local f; for f in "$@"; do [[ "$flags" == *" $f "* ]] || return 1; done; }
if has avx512f avx512dq; then native=avx512; elif has avx2; then native=avx2; else native=portable; fi

# name | POCL_LLVM_CPU_NAME | POCL_KERNELLIB_NAME | kernel path | CPU flags it needs
# (haswell also needs LZCNT, which some hypervisors leave out of /proc/cpuinfo
# while cpuid has it; PoCL checks cpuid itself before it takes the avx2 kernel
# library, and the expected-path test fails a run where it did not)
matrix=(
  "x86-64|x86-64|sse2|portable|sse2"
  "haswell|haswell|avx2|avx2|avx2 fma bmi1 bmi2 f16c movbe popcnt"
  "skylake-avx512|skylake-avx512|avx512|avx512|avx512f avx512dq avx512cd avx512bw avx512vl"
)

# The command-line suites run the same kernels as the unit tests through the binary and check the
# command line, not the kernels: they run once, on the native target, not per target (they were
# 42 % of each target's run).
cli_suites='^(CliTest|LodCliTest|SimulateCliTest|SkippingCliTest|VolumeCliTest)\.'

summary=()
failed=0
for entry in "${matrix[@]}"; do
  IFS='|' read -r name cpu lib path needs <<< "$entry"
  if [ "$(uname -m)" != x86_64 ]; then
    summary+=("$name: not run (the host is $(uname -m), not x86-64)")
    continue
  fi
  # shellcheck disable=SC2086
  if ! has $needs; then
    missing=""
    for f in $needs; do has "$f" || missing+=" $f"; done
    summary+=("$name: not run (this CPU lacks$missing)")
    continue
  fi
  if [ "$path" = "$native" ]; then
    summary+=("$name ($path path): covered by the run above, PoCL's own target on this CPU")
    continue
  fi
  echo "== ISA matrix: OpenCL tests for target $name (POCL_LLVM_CPU_NAME=$cpu POCL_KERNELLIB_NAME=$lib, kernel path $path)"
  start=$(date +%s)
  mkdir -p "$build/pocl-cache/$name"
  if (cd "$build" && POCL_LLVM_CPU_NAME=$cpu POCL_KERNELLIB_NAME=$lib POCL_CACHE_DIR="$build/pocl-cache/$name" \
        FRACVOL_EXPECT_KERNEL_PATH=$path ctest -L opencl -E "$cli_suites" --no-tests=error --output-on-failure \
        -j"$(nproc)" --timeout 600); then
    summary+=("$name ($path path): passed in $(( $(date +%s) - start )) s")
  else
    summary+=("$name ($path path): FAILED")
    failed=1
  fi
done

echo "== ISA matrix on $(grep -m1 '^model name' /proc/cpuinfo 2>/dev/null | cut -d: -f2 | sed 's/^ *//') (own kernel path: $native)"
for line in "${summary[@]}"; do echo "  $line"; done
exit $failed
