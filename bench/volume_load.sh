#!/usr/bin/env bash
# Load speed and peak memory of fracvol's volume readers: the largest shared data set (by voxel
# bytes, from `fracvol info --json`), a 512^3 uint16 raw file and the same voxels as a raw-encoded
# NRRD with an attached header, both made here in TMPDIR and deleted at the end.
# Load: `fracvol info --json` REPS times from a warm page cache (one untimed read first);
# read_seconds is the reader alone (the file into the volume); stats_seconds the value statistics
# and the scene made from them; GB/s = voxel bytes / read_seconds, and / (read + stats) beside it.
# Peak memory: "Maximum resident set size" of `fracvol info` and of a 512x512 render, against the
# voxel bytes V and the brick pool P (docs/volume.md "Memory": about 9.9 B per voxel for a cache
# of the whole volume; the render's own figure is brick_bytes x cache slots from --stats-json).
#   bash bench/volume_load.sh        Env: BUILD (default build), REPS (5), TMPDIR (/tmp)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
fv=${BUILD:-$root/build}/tools/fracvol
data=$root/../shared/data
PY=/usr/bin/python3
tmp=${TMPDIR:-/tmp}
raw=$tmp/bench_512x512x512_uint16.raw
nrrd=$tmp/bench_512x512x512_uint16.nrrd
[ -x "$fv" ] || { echo "volume_load: $fv not found (build fracvol first)" >&2; exit 2; }
trap 'rm -f "$raw" "$nrrd" "$tmp"/bench_volume_load.{png,json,time}' EXIT
echo "fracvol binary: $(stat -c '%y' "$fv"), sha256 $(sha256sum "$fv" | cut -c1-16); 1-minute load $(cut -d' ' -f1 /proc/loadavg)"

# the largest shared data set: voxel bytes as fracvol reads them (a DICOM series is a directory)
largest=$(for f in ct_tooth_nrrd/tooth.nhdr ct_head_headsq_nrrd/quarter.nhdr mri_head_volpack_den/brainsmall.den \
    mri_head_metaimage/HeadMRVolume.mhd mri_brain_nifti_bigendian/anatomical.nii dicom_mr_cptac_sar \
    sim_iron_protein_vtk/ironProt.vtk sim_neghip_slc/neghip.slc \
    microscopy_arabidopsis_embryo_tiff/arabidopsis-embryo.tif microscopy_beads_tiff/Bead_Image1_crop.tif; do
  echo "$("$fv" info --json "$data/$f" | $PY -c 'import json, sys; print(json.load(sys.stdin)["bytes"])') $f"
done | sort -n | tail -1 | cut -d' ' -f2)

# 512^3 uint16, a ball of structured values in a noisy background (not constant, so the
# statistics and the render's transfer function see real data); written slice by slice
$PY - "$raw" "$nrrd" <<'EOF'
import sys
import numpy as np
n = 512
y, x = np.mgrid[0:n, 0:n].astype(np.int32)
hdr = f"NRRD0004\ntype: uint16\ndimension: 3\nsizes: {n} {n} {n}\nendian: little\nencoding: raw\nspacings: 1 1 1\n\n"
with open(sys.argv[1], "wb") as r, open(sys.argv[2], "wb") as h:
    h.write(hdr.encode())
    for z in range(n):
        r2 = (x - 256) ** 2 + (y - 256) ** 2 + (z - 256) ** 2
        v = np.where(r2 < 200 ** 2, 1000 + (r2 >> 6) % 800, 100) + ((x ^ y ^ z) & 63)
        s = v.astype("<u2").tobytes()
        r.write(s)
        h.write(s)
EOF

printf '%-44s %11s %9s %6s | %9s %5s | %10s %9s %11s %6s\n' file "voxel_B" read_s "GB/s" info_MiB "/V" render_MiB pool_MiB "1.2V+P_MiB" ratio
for f in "$data/$largest" "$raw" "$nrrd"; do
  "$fv" info "$f" >/dev/null  # read once: the timed reads come from the page cache
  reads=$(for i in $(seq "${REPS:-5}"); do "$fv" info --json "$f" | $PY -c 'import json, sys; d = json.load(sys.stdin); print(d["bytes"], d["read_seconds"], d["stats_seconds"])'; done)
  /usr/bin/time -v "$fv" info "$f" >/dev/null 2>"$tmp/bench_volume_load.time"
  info_kb=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$tmp/bench_volume_load.time")
  /usr/bin/time -v "$fv" render --volume "$f" --width 512 --height 512 -q -o "$tmp/bench_volume_load.png" \
    --stats-json "$tmp/bench_volume_load.json" 2>"$tmp/bench_volume_load.time"
  render_kb=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$tmp/bench_volume_load.time")
  $PY - "$f" "$info_kb" "$render_kb" "$tmp/bench_volume_load.json" <<EOF
import json, statistics, sys
name, info_kb, render_kb, stats = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), json.load(open(sys.argv[4]))
rows = [l.split() for l in """$reads""".splitlines()]
v, t = int(rows[0][0]), statistics.median(float(r[1]) for r in rows)
ts = statistics.median(float(r[2]) for r in rows)
mib = 1024.0 ** 2
pool_doc = 9.9 * stats["lattice_voxels"]  # docs/volume.md's estimate for a whole-volume cache
pool = stats["brick_bytes"] * stats["cache_slots_per_node"]  # what this render allocated for bricks
limit = 1.2 * v + pool
print(f"{name[-44:]:44s} {v:11d} {t:9.4f} {v / t / 1e9:6.2f} | {info_kb / 1024:9.1f} {info_kb * 1024 / v:5.2f} | "
      f"{render_kb / 1024:10.1f} {pool / mib:9.1f} {limit / mib:11.1f} {render_kb * 1024 / limit:6.2f}"
      f"   (reads {', '.join(r[1][:6] for r in rows)} s; + statistics {ts:.4f} s: {v / (t + ts) / 1e9:.2f} GB/s in all; "
      f"pool by 9.9 B/voxel {pool_doc / mib:.1f} MiB)")
EOF
done
