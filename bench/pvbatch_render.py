#!/usr/bin/env pvbatch
"""Time ParaView 5.11's pvbatch volume rendering of a raw uint8 volume, serial or under MPI.

    PYTHONPATH=/tmp/pvb/pvpy/usr/lib/python3/dist-packages \
    xvfb-run -a -s "-screen 0 1024x768x24" \
      mpirun --allow-run-as-root --oversubscribe --bind-to none -x PYTHONPATH -np 2 \
      pvbatch --disable-xdisplay-test bench/pvbatch_render.py --raw /tmp/pvb/julia_256.raw \
              --dims 256 256 256 --frames 10 --size 512 --png /tmp/pvb/pv_np2.png --json /tmp/pvb/pv_np2.json

(bench/pvbatch_compare.sh sets all of this up; PYTHONPATH points at a private unpacked copy of
python3-paraview because installing that package removes python3-vtk9; leave it out when
python3-paraview is installed. --bind-to none: OpenMPI otherwise pins each rank, and a 1-rank
run, to a single core.)

Runs as an ordinary (non-symmetric) pvbatch script: the Python code executes on rank 0
only, every other rank is a satellite that executes the server-manager commands rank 0
broadcasts. Debian's pvbatch 5.11 is built with X/GLX only, so an X server is needed
(xvfb-run around mpirun; all ranks share the one Xvfb display and render offscreen into
FBOs on Mesa llvmpipe).

Settings copied from ../shared/bench/vtk/render_vtk.py (the VTK 9.1 anchor):
  image SIZE x SIZE, black background, perspective, view angle 30 deg
  opacity TF : (0,0) (40,0) (255,0.6) piecewise linear; ScalarOpacityUnitDistance 1
  colour TF  : RGB space, <=40 blue (0,0.25,1) -> 147.5 orange (1,0.5,0) -> 255 white
  shading    : on, ambient 0.2, diffuse 0.7, specular 0.3, specular power 20
  lighting   : ParaView's light kit switched off, one white headlight of intensity 1
               (what a bare vtkRenderer creates by default)
  interpolation trilinear
  camera     : focal point = volume centre, direction az 35 / el 25 deg (z up),
               ResetCamera() distance, then Azimuth(+STEP) per timed frame.
Not settable through paraview.simple in 5.11 (reported in the JSON as such): ray sample
distance (ParaView's vtkMultiBlockVolumeMapper -> vtkSmartVolumeMapper picks it from the
voxel spacing with AutoAdjustSampleDistances on; render_vtk.py fixes 0.5 voxel) and the
choice between the fixed-point and GPU ray casters, which is only offered as
VolumeRenderingMode (--mode).

Timing: one warm-up frame (reported separately: reading, upload, gradients), then FRAMES
frames; each one = view.StillRender() + glFinish on rank 0's window, wall clock on rank 0
with time.perf_counter().  StillRender on rank 0 drives the collective render on all
ranks, and with more than one rank it includes IceT compositing and the gather of the
final image to rank 0, so the number is the wall time per finished frame.
"""
import argparse
import json
import math
import os
import platform
import statistics
import sys
import time

from paraview.simple import (AddLight, CreateView, GetColorTransferFunction, GetOpacityTransferFunction,
                             ImageReader, SaveScreenshot, Show)
from paraview import servermanager

PARALLEL_NOTE = (
    "Data distribution: ParaView's 'Image Reader' (vtkRawImageFileSeriesReader wrapping vtkImageReader) "
    "honours the per-rank update extent, so with N ranks each rank reads only its own slab of the raw "
    "file (vtkExtentTranslator splits the whole extent, for 2 ranks along z: z 0..127 and 127..255, "
    "one shared point layer so trilinear sampling is seamless). No D3/RedistributeDataSet is needed: "
    "each rank volume-renders its slab into its own framebuffer, and because image-data slabs are "
    "axis-aligned boxes the render view sorts them by their bounds (use_ordered_compositing) and IceT "
    "(vtkIceTCompositePass) alpha-blends the partial images back to front onto rank 0.")

MODES = {"smart": "Smart", "raycast": "Ray Cast Only", "gpu": "GPU Based"}


def job_pids():
    """pids of this job's ranks: pvbatch processes sharing rank 0's parent (mpirun), on this host."""
    me, parent = os.getpid(), os.getppid()
    pids = [me]
    for d in os.listdir("/proc"):
        if not d.isdigit() or int(d) == me:
            continue
        try:
            with open(f"/proc/{d}/stat") as f:
                st = f.read()
        except OSError:
            continue
        comm = st[st.index("(") + 1:st.rindex(")")]
        if comm.startswith("pvbatch") and int(st.rsplit(")", 1)[1].split()[1]) == parent:
            pids.append(int(d))
    return pids


def cpu_snapshot(pids):
    """(machine busy jiffies, jiffies of the job's ranks, wall time)."""
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    busy = sum(v) - v[3] - v[4]  # minus idle and iowait
    own = 0
    for p in pids:
        try:
            with open(f"/proc/{p}/stat") as f:
                st = f.read().rsplit(")", 1)[1].split()
            own += int(st[11]) + int(st[12])  # utime + stime, all threads
        except OSError:
            pass
    return busy, own, time.perf_counter()


def cpu_usage(a, b):
    hz = os.sysconf("SC_CLK_TCK")
    dt = b[2] - a[2]
    tot = (b[0] - a[0]) / hz / dt
    own = (b[1] - a[1]) / hz / dt
    return {"machine_busy_cores": round(tot, 2), "pvbatch_ranks_cores": round(own, 2),
            "other_processes_cores": round(max(0.0, tot - own), 2)}


def png_stats(path):
    """mean RGB and non-black fraction of a PNG, like render_vtk.py's save_png()."""
    try:
        from vtkmodules.vtkIOImage import vtkPNGReader
        from vtkmodules.util.numpy_support import vtk_to_numpy
        r = vtkPNGReader()
        r.SetFileName(path)
        r.Update()
        px = vtk_to_numpy(r.GetOutput().GetPointData().GetScalars())[:, :3]
        return {"png": path, "mean_rgb": [round(float(x), 3) for x in px.mean(axis=0)],
                "nonblack_fraction": round(float((px.max(axis=1) > 0).mean()), 4)}
    except Exception as e:  # numpy missing etc.
        return {"png": path, "stats_error": repr(e)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--raw", required=True, help="raw uint8 volume, x fastest, no header")
    ap.add_argument("--dims", type=int, nargs=3, required=True, metavar=("NX", "NY", "NZ"))
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument("--step", type=float, default=10.0, help="azimuth step per timed frame, degrees")
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--mode", choices=sorted(MODES), default="smart",
                    help="VolumeRenderingMode: smart (ParaView default; GPU mapper, here on llvmpipe), "
                         "gpu, raycast (vtkFixedPointVolumeRayCastMapper)")
    ap.add_argument("--shade", choices=["on", "off"], default="on")
    ap.add_argument("--opacity-lo", type=float, default=40.0)
    ap.add_argument("--png", default=None, help="save the warm-up frame (az 0) as PNG here")
    ap.add_argument("--json", default=None, help="also write the result JSON here")
    args = ap.parse_args()

    conn = servermanager.ActiveConnection
    nranks = conn.GetNumberOfDataPartitions()
    nx, ny, nz = args.dims
    size_expected = nx * ny * nz
    size_file = os.path.getsize(args.raw)
    if size_file != size_expected:
        sys.exit(f"{args.raw}: {size_file} bytes, expected {size_expected} for dims {args.dims} uint8")

    # --- reader (parallel: each rank reads its own extent, see PARALLEL_NOTE) ---
    reader = ImageReader(FileNames=[os.path.abspath(args.raw)])
    reader.DataScalarType = "unsigned char"
    reader.DataByteOrder = "LittleEndian"  # irrelevant for 1 byte
    reader.NumberOfScalarComponents = 1
    reader.FileDimensionality = 3
    reader.DataExtent = [0, nx - 1, 0, ny - 1, 0, nz - 1]
    reader.DataSpacing = [1.0, 1.0, 1.0]
    reader.DataOrigin = [0.0, 0.0, 0.0]
    reader.ScalarArrayName = "scalars"

    # --- view ---
    view = CreateView("RenderView")
    view.ViewSize = [args.size, args.size]
    view.OrientationAxesVisibility = 0
    view.UseColorPaletteForBackground = 0
    view.Background = [0.0, 0.0, 0.0]
    view.MultiSamples = 0
    view.UseFXAA = 0
    view.UseLight = 0  # no light kit ...
    light = AddLight(view=view)  # ... but one headlight, as a bare vtkRenderer would have
    light.Coords = "Headlight"
    light.Intensity = 1.0
    light.DiffuseColor = [1.0, 1.0, 1.0]

    # --- transfer functions, same as render_vtk.py ---
    lo = args.opacity_lo
    lut = GetColorTransferFunction("scalars")
    lut.AutomaticRescaleRangeMode = "Never"
    lut.ColorSpace = "RGB"
    lut.RGBPoints = [0.0, 0.0, 0.25, 1.0,
                     lo, 0.0, 0.25, 1.0,
                     (lo + 255.0) / 2.0, 1.0, 0.5, 0.0,
                     255.0, 1.0, 1.0, 1.0]
    lut.ScalarRangeInitialized = 1.0
    pwf = GetOpacityTransferFunction("scalars")
    pwf.Points = [0.0, 0.0, 0.5, 0.0,  lo, 0.0, 0.5, 0.0,  255.0, 0.6, 0.5, 0.0]  # x, y, midpoint, sharpness
    pwf.ScalarRangeInitialized = 1

    disp = Show(reader, view)
    disp.SetRepresentationType("Volume")
    disp.ColorArrayName = ["POINTS", "scalars"]
    disp.LookupTable = lut
    disp.ScalarOpacityFunction = pwf
    disp.ScalarOpacityUnitDistance = 1.0
    disp.VolumeRenderingMode = MODES[args.mode]
    disp.InterpolationType = "Linear"
    disp.Shade = 1 if args.shade == "on" else 0
    disp.Ambient = 0.2
    disp.Diffuse = 0.7
    disp.Specular = 0.3
    disp.SpecularPower = 20.0

    # --- camera, same as render_vtk.set_camera() ---
    cx, cy, cz = (nx - 1) / 2.0, (ny - 1) / 2.0, (nz - 1) / 2.0
    az, el = math.radians(35.0), math.radians(25.0)
    d = (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el))
    view.CameraFocalPoint = [cx, cy, cz]
    view.CameraPosition = [cx + 1000.0 * d[0], cy + 1000.0 * d[1], cz + 1000.0 * d[2]]
    view.CameraViewUp = [0.0, 0.0, 1.0]
    view.CameraViewAngle = 30.0
    view.CameraParallelProjection = 0
    reader.UpdatePipeline()
    view.ResetCamera(False)  # keeps the direction, fits the bounding sphere (vtkRenderer::ResetCamera)
    cam = view.GetActiveCamera()

    # With several ranks the render must be distributed (IceT). ParaView 5.11 decides when the view
    # is created whether remote rendering is available (an X-display / OpenGL probe on the ranks,
    # vtkPVRenderingCapabilitiesInformation). In 2 of about 12 runs here it came out "not available"
    # ("Some of the representations in this view require remote rendering which, however, is not
    # available") and both ranks then hung in the first render. Fail fast instead of hanging;
    # pvbatch_compare.sh passes --disable-xdisplay-test (skips the probe) and retries once.
    remote_ok = bool(view.GetClientSideObject().GetRemoteRenderingAvailable())
    if nranks > 1 and not remote_ok:
        print(json.dumps({"tool": "pvbatch", "ranks": nranks, "error": "remote rendering not available; "
                          "would deadlock; rerun (or pass --disable-xdisplay-test to pvbatch)"}), flush=True)
        sys.stdout.flush()
        os._exit(3)

    rw = view.GetRenderWindow()  # rank 0's vtkRenderWindow (builtin session)

    def frame():
        t0 = time.perf_counter()
        view.StillRender()
        rw.WaitForCompletion()  # glFinish: llvmpipe may still be rasterising
        return (time.perf_counter() - t0) * 1000.0

    res = {"tool": "pvbatch", "ranks": nranks, "mode": args.mode, "volume_rendering_mode": MODES[args.mode],
           "shade": args.shade == "on", "size": args.size, "dims": args.dims, "raw": os.path.abspath(args.raw),
           "frames_requested": args.frames, "step_deg": args.step, "opacity_lo": lo,
           "sample_distance": "ParaView default (not exposed in 5.11; smart mapper auto from spacing)"}
    res["camera_az0"] = {"position": [round(x, 4) for x in cam.GetPosition()],
                         "focal_point": list(cam.GetFocalPoint()),
                         "view_up": [round(x, 6) for x in cam.GetViewUp()],
                         "view_angle_deg": cam.GetViewAngle()}

    warm = frame()
    res["warmup_ms"] = round(warm, 2)

    # evidence of parallel rendering, read from rank 0's vtkPVRenderView after a render
    pvview = view.GetClientSideObject()
    res["remote_rendering_available"] = remote_ok
    res["distributed_rendering"] = bool(pvview.GetUseDistributedRenderingForRender())
    res["ordered_compositing"] = bool(pvview.GetUseOrderedCompositing())
    di = reader.GetDataInformation()  # aggregated over ranks
    res["points_sum_over_ranks"] = di.GetNumberOfPoints()
    res["points_in_volume"] = size_expected
    res["data_note"] = ("points_sum_over_ranks ~ points_in_volume (+ shared layers) means each rank "
                        "read only its piece; N x points_in_volume would mean every rank read all")
    res["parallel_note"] = PARALLEL_NOTE
    try:
        caps = rw.ReportCapabilities().splitlines()
        res["gl"] = {k: l.split(":", 1)[1].strip() for l in caps for k in ("OpenGL renderer string",
                                                                             "OpenGL version string")
                     if l.startswith(k)}
    except Exception as e:
        res["gl"] = {"error": repr(e)}
    res["render_window_class"] = rw.GetClassName()
    try:  # rank 0's CPU affinity (mpirun binds to a core by default!) and its OS threads
        with open("/proc/self/status") as f:
            res["rank0_cpus_allowed"] = next(l.split(":", 1)[1].strip() for l in f if l.startswith("Cpus_allowed_list"))
        names = [open(f"/proc/self/task/{t}/comm").read().strip() for t in os.listdir("/proc/self/task")]
        res["rank0_threads_after_warmup"] = {n: names.count(n) for n in sorted(set(names))}
    except (OSError, StopIteration):
        pass

    times = []
    pids = job_pids()
    res["rank_pids_seen_on_host"] = len(pids)
    snap0 = cpu_snapshot(pids)
    for _ in range(args.frames):
        cam.Azimuth(args.step)
        times.append(frame())
    res["cpu_load_during_timed_frames"] = cpu_usage(snap0, cpu_snapshot(pids))
    res["frames_ms"] = [round(t, 2) for t in times]
    if times:
        res["median_ms"] = round(statistics.median(times), 2)
        res["min_ms"] = round(min(times), 2)
        res["max_ms"] = round(max(times), 2)
        res["mean_ms"] = round(statistics.mean(times), 2)

    if args.png:  # first frame again (az 0), outside the timed region
        cam.Azimuth(-args.step * len(times))
        SaveScreenshot(os.path.abspath(args.png), view, ImageResolution=[args.size, args.size])
        res["image_az0"] = png_stats(os.path.abspath(args.png))

    import vtkmodules
    res["paraview_version"] = servermanager.vtkSMProxyManager.GetParaViewSourceVersion()
    res["vtkmodules_path"] = os.path.dirname(vtkmodules.__file__)  # must be ParaView's, not python3-vtk9's
    res["env"] = {"python": platform.python_version(), "cpu_count": os.cpu_count(),
                  "LP_NUM_THREADS": os.environ.get("LP_NUM_THREADS"),
                  "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS"),
                  "DISPLAY": os.environ.get("DISPLAY"), "argv": sys.argv}
    line = json.dumps(res, sort_keys=False)
    print(line, flush=True)
    if args.json:
        with open(args.json, "w") as f:
            f.write(line + "\n")


if __name__ == "__main__":
    main()
