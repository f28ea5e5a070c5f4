#!/bin/bash
# Side-by-side frame times: ParaView 5.11 pvbatch (serial and under MPI) volume-rendering the Julia
# benchmark lattice at 512x512, with the transfer function / camera of ../shared/bench/vtk/render_vtk.py.
#   bash bench/pvbatch_compare.sh [OUTDIR]        (default OUTDIR: /tmp/pvb)
# Env: N=256 (lattice N^3), FRAMES=10, SIZE=512, NPS="1 2" (MPI rank counts), MODE=smart|gpu|raycast,
#      SHADE=on|off, BIND=none (mpirun --bind-to; OpenMPI's default for <=2 ranks is "core", which pins
#      a 1-rank run to ONE core), LP_NUM_THREADS (llvmpipe threads per rank, passed through if set),
#      WAIT_IDLE=0 (seconds to wait for other processes to drop below IDLE_THRESH=0.3 cores first),
#      RUN_TIMEOUT=600 (per pvbatch run), PV_FLAGS="--disable-xdisplay-test", NICE=0,
#      TAG="" (suffix for the result file names, e.g. TAG=_run2, so reruns do not overwrite),
#      MAX_OTHER=0.2 (flag a run as CONTENDED when other processes used more cores than this).
#
# Packages. Debian 12's paraview 5.11 Recommends python3-paraview, and python3-paraview Conflicts with
# python3-vtk9: a plain `apt-get install paraview` REMOVES python3-vtk9 (VTK 9.1, used by
# ../shared/bench/vtk) and puts ParaView's own VTK 9.2 under /usr/lib/python3/dist-packages/vtkmodules,
# which /usr/bin/python3 then picks up silently. So this script installs paraview with
# --no-install-recommends and unpacks python3-paraview privately into $OUTDIR/pvpy, handed to pvbatch
# via PYTHONPATH. If python3-paraview is already installed it is used as is.
set -euo pipefail
here=$(dirname "$(readlink -f "$0")")
repo=$(dirname "$here")
shared_vtk=$(readlink -f "$repo/../shared/bench/vtk")
out=$(readlink -m "${1:-/tmp/pvb}"); mkdir -p "$out"
N=${N:-256}; FRAMES=${FRAMES:-10}; SIZE=${SIZE:-512}; NPS=${NPS:-1 2}; MODE=${MODE:-smart}; SHADE=${SHADE:-on}
BIND=${BIND:-none}; WAIT_IDLE=${WAIT_IDLE:-0}; IDLE_THRESH=${IDLE_THRESH:-0.3}; RUN_TIMEOUT=${RUN_TIMEOUT:-600}
PV_FLAGS=${PV_FLAGS---disable-xdisplay-test}; NICE=${NICE:-0}; TAG=${TAG:-}; MAX_OTHER=${MAX_OTHER:-0.2}
PY=/usr/bin/python3   # Debian's python (numpy) for make_volume.py

# ---------------------------------------------------------------- install (idempotent)
need=()
command -v pvbatch  >/dev/null || need+=(paraview)
command -v xvfb-run >/dev/null || need+=(xvfb)
command -v xauth    >/dev/null || need+=(xauth)
command -v mpirun   >/dev/null || need+=(openmpi-bin)
$PY -c 'import numpy' 2>/dev/null || need+=(python3-numpy)
if [ ${#need[@]} -gt 0 ]; then
  echo "installing: ${need[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi
if dpkg-query -W -f='${Status}' python3-paraview 2>/dev/null | grep -q 'ok installed'; then
  pvpath=""                                   # system-wide ParaView Python
else
  pvpath="$out/pvpy/usr/lib/python3/dist-packages"
  if [ ! -f "$pvpath/paraview/simple.py" ]; then
    echo "unpacking python3-paraview into $out/pvpy (not installed: it would remove python3-vtk9)"
    mkdir -p "$out/debs"
    ( cd "$out/debs" && apt-get download -qq python3-paraview 2>/dev/null || \
        { apt-get update -qq && apt-get download -qq python3-paraview; } )
    rm -rf "$out/pvpy"; dpkg-deb -x "$(ls -t "$out"/debs/python3-paraview_*.deb | head -1)" "$out/pvpy"
  fi
fi
export PYTHONPATH="${pvpath}${PYTHONPATH:+:$PYTHONPATH}"
echo "pvbatch: $(pvbatch --version 2>&1 | tail -1) ($(readlink -f "$(command -v pvbatch)")); ParaView python: ${pvpath:-system}"
echo "mpirun:  $(mpirun --version 2>&1 | head -1)"
echo "installed size (dpkg Installed-Size, MiB): $(dpkg-query -W -f='${Installed-Size} ${Package}\n' \
  paraview python3-paraview xvfb 2>/dev/null | awk 'NF==2 {printf "%s=%.0f ", $2, $1/1024}')${pvpath:+ private python3-paraview=$(du -sm "$out/pvpy" | cut -f1)}"

# ---------------------------------------------------------------- lattice
raw="$out/julia_$N.raw"
[ -f "$raw" ] || $PY "$shared_vtk/make_volume.py" --only julia --julia-n "$N" --outdir "$out"

# ---------------------------------------------------------------- pvbatch runs
wait_idle() {  # wait up to $1 s until the machine's busy cores (over 3 s) drop below IDLE_THRESH
  local t0=$SECONDS busy
  while :; do
    busy=$($PY - <<'EOF'
import time
def snap():
    v = [int(x) for x in open("/proc/stat").readline().split()[1:]]
    return sum(v) - v[3] - v[4], time.time()
import os
a = snap(); time.sleep(3); b = snap()
print(f"{(b[0]-a[0]) / os.sysconf('SC_CLK_TCK') / (b[1]-a[1]):.2f}")
EOF
)
    if awk -v b="$busy" -v t="$IDLE_THRESH" 'BEGIN{exit !(b < t)}'; then echo "  machine busy ${busy} cores: go"; return; fi
    if [ $((SECONDS - t0)) -ge "$1" ]; then echo "  WARNING: still ${busy} cores busy after $1 s; running anyway"; return; fi
    echo "  waiting for idle machine (${busy} cores busy)"; sleep 15
  done
}

xflags=(-x PYTHONPATH)
[ -n "${LP_NUM_THREADS:-}" ] && xflags+=(-x LP_NUM_THREADS)
export PARAVIEW_LOG_RENDERING_VERBOSITY=INFO   # per-rank render log (IceT passes) -> evidence in the .log
cmds=()
for np in $NPS; do
  tag="pvbatch_np${np}_${MODE}_shade${SHADE}_${N}${TAG}"
  cmd=(timeout "$RUN_TIMEOUT" nice -n "$NICE" xvfb-run -a -s "-screen 0 1024x768x24"
       mpirun --allow-run-as-root --oversubscribe --bind-to "$BIND" "${xflags[@]}" -np "$np"
       pvbatch $PV_FLAGS "$here/pvbatch_render.py" --raw "$raw" --dims "$N" "$N" "$N"
       --frames "$FRAMES" --size "$SIZE" --mode "$MODE" --shade "$SHADE"
       --png "$out/$tag.png" --json "$out/$tag.json")
  cmds+=("$(printf '%q ' "${cmd[@]}")")
  for attempt in 1 2; do
    [ "$WAIT_IDLE" -gt 0 ] && wait_idle "$WAIT_IDLE"
    echo "run np=$np (attempt $attempt): ${cmds[-1]}"
    rm -f "$out/$tag.json"
    rc=0; "${cmd[@]}" > "$out/$tag.log" 2>&1 || rc=$?
    [ $rc -eq 0 ] && [ -s "$out/$tag.json" ] && break
    echo "  np=$np failed (rc=$rc; 124 = timeout/hang, 3 = remote rendering unavailable); see $out/$tag.log"
  done
done

# ---------------------------------------------------------------- summary
$PY - "$out" "$MODE" "$SHADE" "$N" "$TAG" "$MAX_OTHER" $NPS <<'EOF'
import json, os, re, statistics, sys
from collections import Counter
out, mode, shade, n, runtag, max_other = sys.argv[1:7]
imgs = {}
for np_ in sys.argv[7:]:
    tag = f"pvbatch_np{np_}_{mode}_shade{shade}_{n}{runtag}"
    p = os.path.join(out, tag + ".json")
    if not os.path.exists(p):
        print(f"np={np_}: no result (see {tag}.log)"); continue
    r = json.load(open(p))
    log = re.sub(r"\x1b\[[0-9;]*m", "", open(os.path.join(out, tag + ".log"), errors="replace").read())
    # ParaView's rendering log (PARAVIEW_LOG_RENDERING_VERBOSITY=INFO): one "{ vtkIceTCompositePass ...: Render"
    # per composited frame and rank, followed by IceT's own timers
    icet = Counter(re.findall(r"\[pvbatch\.(\d+)\s*\]vtkIceTCompositePass\S*\s+INFO\|[ .]*\{ vtkIceTCompositePass \(0x[0-9a-f]+\): Render", log))
    icet = {int(k): v for k, v in icet.items()}
    def icet_ms(name):
        v = [float(x) * 1000 for x in re.findall(rf"\[pvbatch\.0\s*\]\S+\s+INFO\|[ .]*{name}: ([0-9.eE+-]+)", log)]
        return round(statistics.median(v), 1) if v else None
    load = r.get("cpu_load_during_timed_frames", {})
    contended = load.get("other_processes_cores", 0.0) > float(max_other)
    print(f"np={np_}: ranks={r['ranks']} distributed={r['distributed_rendering']} ordered_compositing={r['ordered_compositing']} "
          f"IceT renders per rank={dict(sorted(icet.items())) or 'none'} points_sum={r['points_sum_over_ranks']} "
          f"(volume {r['points_in_volume']}){'  CONTENDED: other processes were busy, rerun' if contended else ''}")
    print(f"       warmup {r['warmup_ms']:.0f} ms  median {r['median_ms']:.1f} ms  min {r['min_ms']:.1f} ms  "
          f"max {r['max_ms']:.1f} ms  load {load}  rank0 cpus {r.get('rank0_cpus_allowed')}  png {tag}.png")
    print(f"       frames ms: {r['frames_ms']}")
    if icet:
        print(f"       rank 0 IceT medians over all frames: ICET_RENDER_TIME {icet_ms('ICET_RENDER_TIME')} ms, "
              f"ICET_COMPOSITE_TIME {icet_ms('ICET_COMPOSITE_TIME')} ms")
    imgs[np_] = os.path.join(out, tag + ".png")
if len(imgs) > 1:
    try:
        from vtkmodules.vtkIOImage import vtkPNGReader
        from vtkmodules.util.numpy_support import vtk_to_numpy
        import numpy as np
        def load(p):
            rd = vtkPNGReader(); rd.SetFileName(p); rd.Update()
            return vtk_to_numpy(rd.GetOutput().GetPointData().GetScalars())[:, :3].astype(np.int16)
        ks = list(imgs); a = load(imgs[ks[0]])
        for k in ks[1:]:
            d = np.abs(load(imgs[k]) - a)
            print(f"image np={k} vs np={ks[0]}: mean |diff| {d.mean():.3f}/255, max {d.max()}, "
                  f"pixels differing by >8: {(d.max(axis=1) > 8).mean() * 100:.2f}%")
    except Exception as e:
        print("image comparison skipped:", e)
EOF
echo "commands:"; printf '  %s\n' "${cmds[@]}"

# ====================================================================================================
# fracvol side: added by the main team
# ====================================================================================================
# The same Julia lattice (bench/julia_512_256.json: the fractal of make_volume.py, generated by
# fracvol itself, so no file is read) rendered at 512x512 by fracvol's MPI ranks, with the same
# rank counts and one core per rank (mpirun's default binding for up to two ranks). fracvol renders
# one frame per run (a camera path is issue 16's): each run's "frame" is its tiles alone, like a
# pvbatch frame after the warm-up; "run" is the whole process, the fractal's bricks included.
FRACVOL=${FRACVOL:-$repo/build/tools/fracvol}
if [ -x "$FRACVOL" ]; then
  for np_ in $NPS; do
    frames=(); runs=()
    for i in $(seq 1 "$FRAMES"); do
      json="$out/fracvol_np${np_}_$i$TAG.json"
      t0=$(date +%s.%N)
      mpirun --allow-run-as-root --oversubscribe -np "$np_" "$FRACVOL" render --mpi "$repo/bench/julia_512_256.json" \
        --width "$SIZE" --height "$SIZE" -q -o "$out/fracvol_np${np_}$TAG.png" --stats-json "$json"
      t1=$(date +%s.%N)
      frames+=("$($PY -c "import json; print(json.load(open('$json'))['frame_seconds'] * 1000)")")
      runs+=("$($PY -c "print(($t1 - $t0) * 1000)")")
    done
    $PY - "$np_" "${frames[*]}" "${runs[*]}" <<'PYEOF'
import statistics, sys
np_, frames, runs = sys.argv[1], [float(x) for x in sys.argv[2].split()], [float(x) for x in sys.argv[3].split()]
print(f"fracvol np={np_}: frame median {statistics.median(frames):.1f} ms, min {min(frames):.1f} ms; "
      f"whole run (mpirun, bricks, frame, PNG) median {statistics.median(runs):.0f} ms over {len(runs)} runs")
PYEOF
  done
else
  echo "fracvol side skipped: $FRACVOL not built (bash tools/setup.sh)"
fi
