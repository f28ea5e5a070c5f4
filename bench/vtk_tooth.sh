#!/usr/bin/env bash
# The CT tooth at 512x512: VTK 9.1's vtkFixedPointVolumeRayCastMapper (2 threads), then fracvol,
# back to back, on one scene (bench/tooth_vtk.json: camera, transfer function, shading, step;
# bench/vtk_tooth.py reads the same file and maps it into VTK's world). Prints VTK's median frame,
# fracvol's median frame_seconds over RUNS processes (and kernel_seconds, seconds_total) and the
# ratio fracvol / VTK, then compares the two images. Both use every core: run on an idle machine.
#   bash bench/vtk_tooth.sh [OUTDIR]     (default: a temporary folder, removed at the end)
# Env: BUILD (default build), FRAMES (VTK timed frames, 10), RUNS (fracvol processes, 7),
#      WAIT_IDLE_S (wait up to this long for a 1-minute load below 0.5 first; 0: do not wait, 900).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
fv=${BUILD:-$root/build}/tools/fracvol
scene=$root/bench/tooth_vtk.json
PY=/usr/bin/python3  # Debian's python, for which python3-vtk9 is built
[ -x "$fv" ] || { echo "vtk_tooth: $fv not found (build fracvol first)" >&2; exit 2; }
if [ -n "${1:-}" ]; then out=$(mkdir -p "$1" && cd "$1" && pwd); else out=$(mktemp -d); trap 'rm -rf "$out"' EXIT; fi
if ! $PY -c 'import vtkmodules, numpy' 2>/dev/null || ! command -v xvfb-run >/dev/null; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-vtk9 python3-numpy xvfb xauth >/dev/null
fi

# timings drift with the other users of this shared machine: wait (bounded) for it to be idle
waited=0
while [ "$waited" -lt "${WAIT_IDLE_S:-900}" ] && awk '{exit !($1 >= 0.5)}' /proc/loadavg; do
  echo "waiting for an idle machine (load $(cut -d' ' -f1 /proc/loadavg), ${waited}s)"; sleep 30; waited=$((waited + 30))
done
echo "1-minute load at start: $(cut -d' ' -f1 /proc/loadavg) (waited ${waited}s$(awk '{if ($1 >= 0.5) printf ", not idle: running anyway"}' /proc/loadavg))"
echo "fracvol binary: $(stat -c '%y' "$fv"), sha256 $(sha256sum "$fv" | cut -c1-16)"

echo "== VTK $($PY -c 'from vtkmodules.vtkCommonCore import vtkVersion as v; print(v.GetVTKVersion())') fixed-point mapper, 2 threads"
xvfb-run -a -s "-screen 0 1024x768x24" $PY "$root/bench/vtk_tooth.py" --scene "$scene" --frames "${FRAMES:-10}" \
  --threads 2 --png "$out/vtk_tooth.png" --json "$out/vtk_tooth.json" >/dev/null

echo "== fracvol, ${RUNS:-7} processes (one more before them, untimed: fills PoCL's kernel cache)"
"$fv" render "$scene" -q -o "$out/fracvol_tooth.png"
for i in $(seq "${RUNS:-7}"); do
  "$fv" render "$scene" -q -o "$out/fracvol_tooth.png" --stats-json "$out/fracvol_$i.json"
done

$PY - "$out" <<'EOF'
import glob, json, statistics as st, sys
out = sys.argv[1]
v = json.load(open(f"{out}/vtk_tooth.json"))
runs = [json.load(open(p)) for p in sorted(glob.glob(f"{out}/fracvol_*.json"))]
med = lambda k: 1000 * st.median(r[k] for r in runs)
print(f"CPU target: {runs[0]['device']}, kernel path {runs[0]['kernel_path']}")
print(f"VTK     frame: median {v['median_ms']:.1f} ms, min {v['min_ms']:.1f} ms over {len(v['frames_ms'])} frames"
      f" (warm-up {v['warmup_ms']:.0f} ms); camera {v['camera_position']} -> {v['camera_focal_point']}")
print(f"fracvol frame: median {med('frame_seconds'):.1f} ms, min {1000 * min(r['frame_seconds'] for r in runs):.1f} ms"
      f" over {len(runs)} processes; kernels alone {med('kernel_seconds'):.1f} ms; seconds_total {med('seconds_total'):.0f} ms")
print(f"ratio fracvol / VTK (median frames): {med('frame_seconds') / v['median_ms']:.2f}   (goal <= 0.5)")
print(f"1-minute load during VTK: {v['loadavg_1min_before_after']}")
EOF
echo "== images ($out/vtk_tooth.png, $out/fracvol_tooth.png; fracvol's PNG is sRGB, VTK's linear)"
$PY "$root/bench/vtk_tooth.py" --compare "$out/vtk_tooth.png" "$out/fracvol_tooth.png"
echo "1-minute load at the end: $(cut -d' ' -f1 /proc/loadavg)"
