#!/usr/bin/env bash
# MPI ranks on this machine (docs/mpi.md): one rank against two, one core per rank (mpirun binds
# each rank to one core for up to two ranks; --cores-per-rank 1 makes the one-rank run one core
# too), runs interleaved so that drift on a shared machine hits both alike; then the messages per
# frame of 2 and 4 ranks against the in-process simulation's prediction.
#   bash bench/mpi_speedup.sh [RUNS]     (default 5; needs ./build, tools/setup.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-5}
fracvol=./build/tools/fracvol
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
mpi="mpirun --allow-run-as-root --oversubscribe"
py=/usr/bin/python3

field() { $py -c "import json,sys; j=json.load(open(sys.argv[1])); print(j$2)" "$1"; }

for scene in bench/julia_512_256.json default; do
  arg=$scene; [ "$scene" = default ] && arg=""
  declare -A wall=() frame=() bricks=()
  for i in $(seq 1 "$runs"); do
    for p in 1 2; do
      t0=$(date +%s.%N)
      $mpi -np $p $fracvol render --mpi $arg --cores-per-rank 1 -q -o "$out/p$p.png" --stats-json "$out/p$p.json"
      t1=$(date +%s.%N)
      wall[$p]+="$($py -c "print($t1 - $t0)") "
      frame[$p]+="$(field "$out/p$p.json" "['frame_seconds']") "
      bricks[$p]+="$(field "$out/p$p.json" "['produce_seconds']") "
    done
    cmp -s "$out/p1.png" "$out/p2.png" || { echo "images differ ($scene)"; exit 1; }
  done
  $py - "$scene" "${wall[1]}" "${wall[2]}" "${bricks[1]}" "${bricks[2]}" "${frame[1]}" "${frame[2]}" <<'PY'
import statistics as st, sys
name = sys.argv[1]
w1, w2, b1, b2, f1, f2 = ([float(x) for x in a.split()] for a in sys.argv[2:8])
m = st.median
print(f"{name}: median of {len(w1)} runs, 1 rank -> 2 ranks (one core each)")
print(f"  whole run (mpirun to the PNG in place): {m(w1):.2f} s -> {m(w2):.2f} s = {m(w1)/m(w2):.2f}x")
print(f"  bricks (the start):                     {m(b1):.3f} s -> {m(b2):.3f} s = {m(b1)/m(b2):.2f}x")
print(f"  frame (the tiles):                      {m(f1):.3f} s -> {m(f2):.3f} s = {m(f1)/m(f2):.2f}x")
print(f"  bricks + frame:                         {m(b1)+m(f1):.3f} s -> {m(b2)+m(f2):.3f} s = {(m(b1)+m(f1))/(m(b2)+m(f2)):.2f}x")
PY
  unset wall frame bricks
done

echo "messages per frame (bench/julia_512_256.json), real against the simulation's prediction:"
for p in 2 4; do
  for schedule in static dynamic; do
    $mpi -np $p $fracvol render --mpi bench/julia_512_256.json --schedule $schedule -q -o "$out/m.png" --stats-json "$out/m.json"
    $py - "$out/m.json" "$p" "$schedule" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
print(f"  P={sys.argv[2]} {sys.argv[3]:8s}: {j['messages']} messages, {j['message_bytes']/1e6:.2f} MB; "
      f"predicted {j['mpi']['predicted_messages']}, {j['mpi']['predicted_message_bytes']/1e6:.2f} MB; "
      f"brick replies {j['message_kinds']['brick-reply']['messages']} "
      f"(predicted {j['mpi']['predicted_message_kinds']['brick-reply']['messages']})")
PY
  done
done
