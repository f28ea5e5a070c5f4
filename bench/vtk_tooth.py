#!/usr/bin/env python3
"""VTK 9.1's vtkFixedPointVolumeRayCastMapper on a fracvol volume scene (default: bench/tooth_vtk.json).

The view, transfer function, shading, step and image size are read from the fracvol scene file, so
that both renderers are given one description:
  - camera: fracvol centres the visible part of the volume (voxels at or above the value where the
    transfer function's opacity starts, plus one voxel of margin) on its origin and scales it so that
    half that box's diagonal is 1.2 scene units (host/volume/volume_scene.cpp, sceneForVolume);
    the same box is computed here and the scene camera mapped back into VTK's world (index * spacing);
  - transfer.points (window units [0, 1]) become scalar values lo + t * (hi - lo) of the window;
    their opacity is per unit of the smallest spacing in fracvol, i.e. VTK's scalar opacity with
    ScalarOpacityUnitDistance = smallest spacing;
  - shading: VTK's automatic headlight has a black ambient colour (vtkLight's default), which would
    drop the ambient term, so a white headlight is added explicitly; VTK's volume shader is
    Blinn-Phong with two-sided lighting, as fracvol's "blinn-phong".
Timing: one warm-up render (gradients, tables), then --frames renders of the same view, wall clock.
Run under an X server (Debian's VTK 9.1 is built for GLX only):
  xvfb-run -a -s "-screen 0 1024x768x24" /usr/bin/python3 bench/vtk_tooth.py --png /tmp/vtk.png
"""
import argparse
import json
import os
import statistics
import time

import numpy as np
from vtkmodules.vtkCommonCore import vtkVersion
from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
from vtkmodules.vtkIOImage import vtkNrrdReader, vtkPNGReader, vtkPNGWriter
from vtkmodules.vtkRenderingCore import (vtkColorTransferFunction, vtkLight, vtkRenderer, vtkRenderWindow,
                                         vtkVolume, vtkVolumeProperty, vtkWindowToImageFilter)
from vtkmodules.vtkRenderingVolume import vtkFixedPointVolumeRayCastMapper
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (object factory overrides: render window, image helper)
import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401
from vtkmodules.util.numpy_support import vtk_to_numpy

HERE = os.path.dirname(os.path.abspath(__file__))
SCENE_RADIUS = 1.2  # kSceneRadius, host/volume/volume_scene.h


def read_nrrd_numpy(path):
    """The NRRD's voxels as (z, y, x) with numpy, to check what vtkNrrdReader gives."""
    head = {}
    for line in open(path, encoding="latin-1"):
        if ":" in line and not line.startswith("#"):
            k, v = line.split(":", 1)
            head[k.strip()] = v.strip()
    assert head.get("encoding") == "raw" and head.get("type") in ("unsigned short", "ushort", "uint16"), head
    nx, ny, nz = (int(s) for s in head["sizes"].split())
    dt = np.dtype(">u2" if head.get("endian") == "big" else "<u2")
    data = os.path.join(os.path.dirname(path), head["data file"])
    return np.fromfile(data, dtype=dt).reshape(nz, ny, nx)


def load(path):
    r = vtkNrrdReader()
    r.SetFileName(path)
    r.Update()
    img = r.GetOutput()
    vtk_vals = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(img.GetDimensions()[::-1])
    ref = read_nrrd_numpy(path)
    if not np.array_equal(vtk_vals, ref):  # the camera mapping and the TF assume the same values
        raise SystemExit(f"vtkNrrdReader's values differ from the file's ({vtk_vals.min()}..{vtk_vals.max()})")
    assert img.GetOrigin() == (0.0, 0.0, 0.0), img.GetOrigin()  # world = index * spacing below
    return img, ref


def fracvol_frame(arr, spacing, window, tf):
    """sceneForVolume's centre (world) and world units per scene unit for this transfer function."""
    pts, (d0, d1) = tf["points"], tf.get("domain", [0.0, 1.0])
    lo, hi = window
    thr = -np.inf
    if pts[0]["rgba"][3] <= 0:  # visibleFrom(): the value before the first point with opacity
        thr = np.inf
        for a, b in zip(pts, pts[1:]):
            if b["rgba"][3] > 0:
                thr = lo + (a["value"] - d0) / (d1 - d0) * (hi - lo)
                break
    d = arr.shape[::-1]  # x, y, z
    first, last = [0, 0, 0], [n - 1 for n in d]
    mask = arr >= thr
    if mask.any():
        idx = [np.nonzero(mask.any(axis=tuple(i for i in range(3) if i != 2 - a)))[0] for a in range(3)]
        first = [max(0, int(i.min()) - 1) for i in idx]
        last = [min(n - 1, int(i.max()) + 1) for i, n in zip(idx, d)]
    centre = np.array([0.5 * (f + l) * s for f, l, s in zip(first, last, spacing)])
    extent = np.array([max(l - f, 1) * s for f, l, s in zip(first, last, spacing)])
    return centre, 0.5 * float(np.linalg.norm(extent)) / SCENE_RADIUS, thr, (first, last)


def make_property(scene, window, spacing):
    tf, sh = scene["transfer"], scene["shading"]
    d0, d1 = tf.get("domain", [0.0, 1.0])
    lo, hi = window
    otf, ctf = vtkPiecewiseFunction(), vtkColorTransferFunction()
    ctf.SetColorSpaceToRGB()
    for p in tf["points"]:
        v = lo + (p["value"] - d0) / (d1 - d0) * (hi - lo)
        otf.AddPoint(v, p["rgba"][3])
        ctf.AddRGBPoint(v, *p["rgba"][:3])
    prop = vtkVolumeProperty()
    prop.SetScalarOpacity(otf)
    prop.SetColor(ctf)
    prop.SetInterpolationTypeToLinear()
    prop.SetScalarOpacityUnitDistance(min(spacing))  # fracvol: opacity per smallest voxel spacing
    prop.SetAmbient(sh["ambient"])
    prop.SetDiffuse(sh["diffuse"])
    prop.SetSpecular(sh["specular"])
    prop.SetSpecularPower(sh["shininess"])
    prop.SetShade(sh["model"] != "none")
    return prop


def png_array(path):
    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    im = r.GetOutput()
    w, h, _ = im.GetDimensions()
    return vtk_to_numpy(im.GetPointData().GetScalars()).reshape(h, w, -1)[..., :3].astype(np.float64)


def compare(vtk_png, fv_png):
    """Silhouettes and grey levels of the two images; fracvol writes sRGB, VTK the linear values."""
    a, b = png_array(vtk_png), png_array(fv_png)
    s = b / 255.0
    b_lin = 255.0 * np.where(s <= 0.04045, s / 12.92, ((s + 0.055) / 1.055) ** 2.4)
    ma, mb = a.max(axis=2) > 4, b_lin.max(axis=2) > 4

    def bbox(m):
        ys, xs = np.nonzero(m)
        return [int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())] if xs.size else None
    both = ma | mb
    return {"vtk_foreground": round(float(ma.mean()), 4), "fracvol_foreground": round(float(mb.mean()), 4),
            "silhouette_iou": round(float((ma & mb).sum() / max(1, both.sum())), 4),
            "bbox_vtk_xyxy": bbox(ma), "bbox_fracvol_xyxy": bbox(mb),
            "mean_vtk": round(float(a[both].mean()), 2), "mean_fracvol_linear": round(float(b_lin[both].mean()), 2),
            "mean_fracvol_srgb": round(float(b[both].mean()), 2),
            "mean_abs_diff_linear": round(float(np.abs(a - b_lin)[both].mean()), 2)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default=os.path.join(HERE, "tooth_vtk.json"), help="fracvol volume scene")
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--png", help="write the warm-up frame here")
    ap.add_argument("--json", help="write the results here")
    ap.add_argument("--compare", nargs=2, metavar=("VTK_PNG", "FRACVOL_PNG"),
                    help="only compare two PNGs of the scene (no rendering) and print the figures as JSON")
    ap.add_argument("--vtk-default-light", action="store_true",
                    help="keep VTK's automatic headlight (black ambient colour: no ambient term)")
    args = ap.parse_args()
    if args.compare:
        print(json.dumps(compare(*args.compare)))
        return

    scene = json.load(open(args.scene))
    vol_path = os.path.join(os.path.dirname(os.path.abspath(args.scene)), scene["volume"]["path"])
    img, arr = load(vol_path)
    spacing = img.GetSpacing()
    level, width = scene["volume"]["window"]
    window = (level - width / 2, level + width / 2)
    centre, wpsu, thr, box = fracvol_frame(arr, spacing, window, scene["transfer"])
    cam_s, rnd = scene["camera"], scene["render"]

    renwin = vtkRenderWindow()
    renwin.SetSize(rnd["width"], rnd["height"])
    renwin.SetMultiSamples(0)
    renwin.SetOffScreenRendering(1)
    ren = vtkRenderer()
    ren.SetBackground(*rnd.get("background", [0, 0, 0]))
    renwin.AddRenderer(ren)
    if not args.vtk_default_light:
        light = vtkLight()
        light.SetLightTypeToHeadlight()
        light.SetAmbientColor(1.0, 1.0, 1.0)  # else the volume's ambient coefficient has no effect
        ren.AddLight(light)

    m = vtkFixedPointVolumeRayCastMapper()
    m.SetInputData(img)
    m.AutoAdjustSampleDistancesOff()
    m.LockSampleDistanceToInputSpacingOff()
    m.SetSampleDistance(rnd["step"] * min(spacing))  # fracvol's step is in smallest spacings
    m.SetInteractiveSampleDistance(rnd["step"] * min(spacing))
    m.SetImageSampleDistance(1.0)
    m.SetMinimumImageSampleDistance(1.0)
    m.SetMaximumImageSampleDistance(1.0)
    m.IntermixIntersectingGeometryOff()
    m.SetNumberOfThreads(args.threads)
    vol = vtkVolume()
    vol.SetMapper(m)
    vol.SetProperty(make_property(scene, window, spacing))
    ren.AddVolume(vol)

    cam = ren.GetActiveCamera()  # scene units -> world: centre + wpsu * p (the tooth has no rotation)
    assert cam_s.get("projection", "perspective") == "perspective"
    cam.SetPosition(*(centre + wpsu * np.array(cam_s["eye"])))
    cam.SetFocalPoint(*(centre + wpsu * np.array(cam_s.get("target", [0, 0, 0]))))
    cam.SetViewUp(*cam_s.get("up", [0, 0, 1]))
    cam.SetViewAngle(cam_s.get("fov_deg", 36.0))  # both vertical
    ren.ResetCameraClippingRange()

    def frame():
        t0 = time.perf_counter()
        renwin.Render()
        return (time.perf_counter() - t0) * 1000.0

    load0 = open("/proc/loadavg").read().split()[0]
    warm = frame()
    if args.png:  # read back outside the timed frames
        w2i = vtkWindowToImageFilter()
        w2i.SetInput(renwin)
        w2i.SetInputBufferTypeToRGB()
        w2i.ReadFrontBufferOff()
        w2i.ShouldRerenderOff()
        w2i.Update()
        wr = vtkPNGWriter()
        wr.SetFileName(args.png)
        wr.SetInputData(w2i.GetOutput())
        wr.Write()
    times = [frame() for _ in range(args.frames)]
    res = {"vtk": vtkVersion.GetVTKVersion(), "mapper": m.GetClassName(), "threads": m.GetNumberOfThreads(),
           "size": [rnd["width"], rnd["height"]], "sample_distance": m.GetSampleDistance(),
           "opacity_from_value": thr, "content_box_first_last": box, "centre_world": centre.round(4).tolist(),
           "world_per_scene_unit": round(wpsu, 6), "camera_position": [round(v, 4) for v in cam.GetPosition()],
           "camera_focal_point": [round(v, 4) for v in cam.GetFocalPoint()], "view_angle": cam.GetViewAngle(),
           "warmup_ms": round(warm, 1), "frames_ms": [round(t, 1) for t in times],
           "median_ms": round(statistics.median(times), 1), "min_ms": round(min(times), 1),
           "loadavg_1min_before_after": [load0, open("/proc/loadavg").read().split()[0]]}
    print(json.dumps(res))
    if args.json:
        json.dump(res, open(args.json, "w"), indent=1)


if __name__ == "__main__":
    main()
