# Sourced by the benchmark scripts: target_env NAME sets target_vars to the
# environment that makes PoCL compile for CPU target NAME (native, haswell,
# x86-64, skylake-avx512), each with a kernel cache of its own, or returns 1
# with target_why when this CPU cannot execute that target.
target_flags=" $(grep -m1 '^flags' /proc/cpuinfo 2>/dev/null | cut -d: -f2) "
target_env() {
  local needs="" cpu="" lib="" f
  target_vars=()
  case "$1" in
    native) target_vars=(POCL_CACHE_DIR="${TARGET_CACHE_ROOT:-$HOME/.cache/fracvol-bench}/native"); return 0 ;;
    x86-64) cpu=x86-64 lib=sse2 needs="sse2" ;;
    haswell) cpu=haswell lib=avx2 needs="avx2 fma bmi1 bmi2 f16c movbe popcnt" ;;
    skylake-avx512) cpu=skylake-avx512 lib=avx512 needs="avx512f avx512dq avx512cd avx512bw avx512vl" ;;
    *) target_why="unknown target (native, haswell, x86-64, skylake-avx512)"; return 1 ;;
  esac
  for f in $needs; do
    [[ "$target_flags" == *" $f "* ]] || { target_why="this CPU lacks $f"; return 1; }
  done
  target_vars=(POCL_LLVM_CPU_NAME=$cpu POCL_KERNELLIB_NAME=$lib
               POCL_CACHE_DIR="${TARGET_CACHE_ROOT:-$HOME/.cache/fracvol-bench}/$1")
}
