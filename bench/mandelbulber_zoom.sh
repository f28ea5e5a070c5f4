#!/bin/bash
# The zoom of bench/lod_zoom (examples/deep_zoom.json) rendered by Mandelbulber2 as a surface, for
# scale (docs/lod.md, bench/README.md): the same quaternion Julia set (formula 5, quaternion,
# Julia mode, c = (-0.123, 0.745, 0), 32 iterations), the same cameras (the --zoom-to sequence
# scaled about the point), 512 x 512, frames 0, 60 and 119 of 120, one run each.
#   bash bench/mandelbulber_zoom.sh [FRAMES...]     (needs: apt-get install mandelbulber2)
set -euo pipefail
point=(0.22397618790270091 -0.54749734820660256 0.79635977920960332)
eye=(0.9 -2.2 3.2)
target=(0 0 0)
factor=1e4
n=120
out=${OUT:-/tmp/mandelbulber_zoom}
mkdir -p "$out"
frames=("$@")
[ ${#frames[@]} -gt 0 ] || frames=(0 60 119)
for f in "${frames[@]}"; do
  read -r ex ey ez tx ty tz <<< "$(python3 -c "
m = $factor ** ($f / ($n - 1))
p = [${point[0]}, ${point[1]}, ${point[2]}]; e = [${eye[0]}, ${eye[1]}, ${eye[2]}]; t = [${target[0]}, ${target[1]}, ${target[2]}]
print(*['%.17g' % (p[i] + (e[i] - p[i]) / m) for i in range(3)], *['%.17g' % (p[i] + (t[i] - p[i]) / m) for i in range(3)])")"
  settings="$out/frame_$f.fract"
  cat > "$settings" <<FRACT
# Mandelbulber settings file
# version 2.20
# only modified parameters
[main_parameters]
camera $ex $ey $ez;
target $tx $ty $tz;
camera_top 0 0 1;
fov 0.6498;
formula_1 5;
julia_mode true;
julia_c -0.123 0.745 0;
N 32;
bailout 4;
image_width 512;
image_height 512;
ambient_occlusion_enabled false;
raytraced_reflections false;
[fractal_1]
FRACT
  start=$(date +%s.%N)
  mandelbulber2 -n -f png -o "$out/frame_$f.png" "$settings" > "$out/frame_$f.log" 2>&1
  end=$(date +%s.%N)
  echo "mandelbulber2 frame $f: $(python3 -c "print('%.2f' % ($end - $start))") s"
done
