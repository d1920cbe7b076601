#!/usr/bin/env python3
r"""Render a lumivol scene file with VTK's GPU volume ray caster, for a side-by-side.

The scene file is lumivol's own (`lumivol render --demo NAME --save-scene X.json` writes
one for a demo, its built-in volumes beside it as raw + sidecar). This script gives VTK
the same volumes with the same affines, the same windows and transfer functions, the
same camera, step and image size, and writes a PNG and one JSON line. It is a peer
check, never part of lumivol or its CI. Install (outside the repo):

    python3 -m venv ../.venv-vtk && ../.venv-vtk/bin/pip install vtk==9.7.1 numpy nibabel
    ../.venv-vtk/bin/python docs/peers/vtk_scene.py pair.json --out vtk-pair.png

How lumivol's scene maps onto VTK:
- volumes: .raw (+ .raw.json sidecar) or .nii/.nii.gz (nibabel); physical values
  (stored × value_scale + value_offset) go to VTK as float32 with the voxel size (the
  affine's column lengths) as spacing, and the rest of the index-to-world affine
  becomes the vtkVolume's user matrix, so rotations and flipped axes are kept and the
  step and the opacity unit distance are in world mm.
- transfer function: each control point at value lo + s·(hi − lo) of the window, its
  colour as the colour, its opacity (per reference length, raised to density_scale) as
  the scalar opacity with ScalarOpacityUnitDistance = reference_length_mm. Both sides
  interpolate linearly and clamp outside the window. β (scatter) has no VTK equivalent.
- clip planes and crops: VTK's clipping planes cut every volume of a vtkMultiVolume
  alike, while lumivol cuts only the volumes marked "clipped". So the script removes
  clipped or cropped voxels from the data instead: their value goes below the window,
  where the opacity is zero, blended over one voxel across a plane, per volume.
- light: one volume gets a directional scene light from the scene's light direction;
  several volumes get VTK's headlight, the only light vtkMultiVolume shades with.
  Shading: ambient 0.2, diffuse 0.8, specular 0.3 (power 20), VTK's usual preset.
"""

import argparse
import json
import math
import os
import sys
import time


def parse_args(argv=None):
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scene", help="lumivol scene file (.json)")
    p.add_argument("--out", required=True, help="PNG to write")
    p.add_argument("--size", default="512x384", help="image size WxH (default 512x384)")
    p.add_argument("--sample-distance", type=float, default=None,
                   help="ray step in mm (default: the scene's settings.step_mm, else 0.5)")
    p.add_argument("--frames", type=int, default=3,
                   help="timed frames after the first (default 3); the JSON gives the median")
    args = p.parse_args(argv)
    try:
        args.width, args.height = (int(v) for v in args.size.lower().split("x"))
    except ValueError:
        p.error("--size must look like 512x384")
    if args.width < 1 or args.height < 1 or args.frames < 1:
        p.error("--size and --frames must be positive")
    return args


def load_voxels(path):
    """(float32 physical values indexed [i, j, k], 4x4 world-from-index affine)."""
    import numpy as np
    if path.endswith(".raw") or path.endswith(".raw.json"):
        sidecar = path if path.endswith(".json") else path + ".json"
        with open(sidecar) as f:
            sc = json.load(f)
        raw = os.path.join(os.path.dirname(sidecar), sc.get("file") or
                           os.path.basename(sidecar)[:-len(".json")])
        kinds = {"u8": "u1", "i8": "i1", "u16": "u2", "i16": "i2", "u32": "u4",
                 "i32": "i4", "f32": "f4", "f64": "f8"}
        if sc["type"] not in kinds:
            raise ValueError(f"{sidecar}: type {sc['type']!r} is not one of {list(kinds)}")
        order = ">" if sc.get("endianness") == "big" else "<"
        nx, ny, nz = sc["dims"]
        data = np.fromfile(raw, dtype=order + kinds[sc["type"]],
                           offset=sc.get("header_bytes", 0))
        if data.size != nx * ny * nz:
            raise ValueError(f"{raw}: {data.size} voxels, the sidecar says {nx}x{ny}x{nz}")
        arr = data.reshape((nz, ny, nx)).transpose(2, 1, 0).astype(np.float32)
        arr = arr * sc.get("value_scale", 1.0) + sc.get("value_offset", 0.0)
        if "affine" in sc:
            aff = np.array(sc["affine"], dtype=float)
        else:
            aff = np.diag(list(sc.get("spacing_mm", [1.0, 1.0, 1.0])) + [1.0])
        return arr, aff
    if path.endswith(".nii") or path.endswith(".nii.gz"):
        import nibabel as nib
        img = nib.load(path)
        arr = np.asanyarray(img.get_fdata(dtype=np.float32))
        if arr.ndim != 3:
            raise ValueError(f"{path}: expected a 3-D volume, got shape {arr.shape}")
        return arr, np.array(img.affine, dtype=float)
    raise ValueError(f"{path}: this script reads .raw (+ sidecar) and .nii(.gz) only")


def kept_weight(arr, aff, vol, planes):
    """1 where lumivol keeps the voxel, 0 where it does not: outside the crop, or, when
    the volume is clipped, on the removed side of a plane. Near a plane the weight
    ramps over one voxel along the signed distance, so that the interpolated field
    crosses the transfer function's edge on the plane instead of on a voxel staircase."""
    import numpy as np
    keep = np.ones(arr.shape, dtype=np.float32)
    crop = vol.get("crop")
    if crop:
        lo, hi = crop["min"], crop["max"]
        idx = np.indices(arr.shape)
        for ax in range(3):
            keep *= ((idx[ax] >= lo[ax]) & (idx[ax] <= hi[ax])).astype(np.float32)
    if vol.get("clipped", True) and planes:
        i, j, k = np.indices(arr.shape, dtype=np.float32)
        world = [aff[r, 0] * i + aff[r, 1] * j + aff[r, 2] * k + aff[r, 3] for r in range(3)]
        voxel = float(np.cbrt(abs(np.linalg.det(aff[:3, :3]))))
        for pl in planes:
            (px, py, pz), n = pl["point"], np.array(pl["normal"], dtype=float)
            n = n / np.linalg.norm(n)
            dist = (world[0] - px) * n[0] + (world[1] - py) * n[1] + (world[2] - pz) * n[2]
            keep *= np.clip(dist / voxel + 0.5, 0.0, 1.0).astype(np.float32)
    return keep


def make_volume(vol, base, planes):
    import numpy as np
    from vtkmodules.util import numpy_support
    from vtkmodules.vtkCommonMath import vtkMatrix4x4
    from vtkmodules.vtkCommonDataModel import vtkImageData, vtkPiecewiseFunction
    from vtkmodules.vtkRenderingCore import (vtkColorTransferFunction, vtkVolume,
                                             vtkVolumeProperty)
    arr, aff = load_voxels(os.path.join(base, vol["path"]))
    lo, hi = vol["window"]
    tf = vol["transfer_function"]
    if isinstance(tf, str):
        raise ValueError(f"{vol['path']}: a preset name ({tf!r}); save the scene with "
                         "lumivol so that the TF is written as points")
    below = lo - (hi - lo)  # a value the TF maps to s = 0 … clamped: zero opacity
    keep = kept_weight(arr, aff, vol, planes)
    arr = np.float32(below) + keep * (arr - np.float32(below))
    # VTK takes the sample distance and the opacity unit distance in the image's own
    # units, before the user matrix: give the image the voxel size (the affine's column
    # lengths) and the user matrix only the rest, so that both are in world mm.
    spacing = np.linalg.norm(aff[:3, :3], axis=0)
    img = vtkImageData()
    img.SetDimensions(*arr.shape)
    img.SetSpacing(*(float(x) for x in spacing))
    img.SetOrigin(0.0, 0.0, 0.0)
    placement = aff @ np.diag(list(1.0 / spacing) + [1.0])
    scalars = numpy_support.numpy_to_vtk(arr.ravel(order="F"), deep=True)
    scalars.SetName("scalars")
    img.GetPointData().SetScalars(scalars)

    ctf, otf = vtkColorTransferFunction(), vtkPiecewiseFunction()
    density = vol.get("density_scale", 1.0)
    points = tf["points"]

    def opacity(pt):
        return 1.0 - (1.0 - min(pt["opacity"], 0.9999)) ** density
    if (keep < 1.0).any():
        # The removed voxels stay clear, and values just under the window keep the first
        # point's opacity, as lumivol's TF holds it below its first point.
        otf.AddPoint(below, 0.0)
        otf.AddPoint(lo - 1e-3 * (hi - lo), opacity(points[0]))
    for pt in points:
        v = lo + pt["s"] * (hi - lo)
        ctf.AddRGBPoint(v, *pt["color"])
        otf.AddPoint(v, opacity(pt))
    prop = vtkVolumeProperty()
    prop.SetColor(ctf)
    prop.SetScalarOpacity(otf)
    prop.SetScalarOpacityUnitDistance(tf.get("reference_length_mm", 1.0))
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOn()
    prop.SetAmbient(0.2)
    prop.SetDiffuse(0.8)
    prop.SetSpecular(0.3)
    prop.SetSpecularPower(20.0)

    m = vtkMatrix4x4()
    for r in range(4):
        for c in range(4):
            m.SetElement(r, c, float(placement[r, c]))
    v = vtkVolume()
    v.SetProperty(prop)
    v.SetUserMatrix(m)
    return img, v, int((keep < 1.0).sum())


def main(argv=None):
    args = parse_args(argv)
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import statistics
    import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (OpenGL factory overrides)
    import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401
    from vtkmodules.vtkCommonCore import vtkVersion
    from vtkmodules.vtkIOImage import vtkPNGWriter
    from vtkmodules.vtkRenderingCore import (vtkLight, vtkRenderer, vtkRenderWindow,
                                             vtkWindowToImageFilter)
    from vtkmodules.vtkRenderingVolume import vtkGPUVolumeRayCastMapper, vtkMultiVolume

    with open(args.scene) as f:
        scene = json.load(f)
    base = os.path.dirname(os.path.abspath(args.scene))
    planes = scene.get("clip_planes", [])
    vols = [v for v in scene["volumes"] if v.get("visible", True)]
    if not vols:
        raise ValueError(f"{args.scene}: no visible volume")
    step = args.sample_distance or scene.get("settings", {}).get("step_mm", 0.5)

    mapper = vtkGPUVolumeRayCastMapper()
    mapper.SetBlendModeToComposite()
    mapper.SetAutoAdjustSampleDistances(0)
    mapper.SetLockSampleDistanceToInputSpacing(0)
    mapper.SetSampleDistance(step)
    mapper.SetImageSampleDistance(1.0)
    mapper.SetUseJittering(1)  # as lumivol jitters its samples: no wood-grain bands
    built = [make_volume(v, base, planes) for v in vols]
    for i, (img, _vol, _cut) in enumerate(built):
        mapper.SetInputDataObject(i, img)
    if len(built) > 1:
        prop3d = vtkMultiVolume()
        prop3d.SetMapper(mapper)
        for i, (_img, vol, _cut) in enumerate(built):
            prop3d.SetVolume(vol, i)
    else:
        prop3d = built[0][1]
        prop3d.SetMapper(mapper)

    ren = vtkRenderer()
    ren.SetBackground(0.0, 0.0, 0.0)
    ren.AddVolume(prop3d)
    cam_spec = scene["camera"]
    cam = ren.GetActiveCamera()
    cam.SetPosition(*cam_spec["position"])
    cam.SetFocalPoint(*cam_spec["target"])
    cam.SetViewUp(*cam_spec.get("up", [0.0, 0.0, 1.0]))
    cam.SetViewAngle(cam_spec.get("fov_y_deg", 30.0))
    cam.OrthogonalizeViewUp()
    light_kind = "headlight"
    if len(built) == 1:
        d = scene.get("light", {}).get("direction", [0.4, 0.8, 0.6])
        n = math.sqrt(sum(x * x for x in d))
        light = vtkLight()
        light.SetLightTypeToSceneLight()
        light.SetPositional(0)
        t = cam_spec["target"]
        light.SetFocalPoint(*t)
        light.SetPosition(*(t[a] + d[a] / n for a in range(3)))
        ren.AddLight(light)
        light_kind = "scene light from light.direction"

    rw = vtkRenderWindow()
    rw.SetOffScreenRendering(1)
    rw.SetMultiSamples(0)
    rw.SetSize(args.width, args.height)
    rw.AddRenderer(ren)
    ren.ResetCameraClippingRange()
    t0 = time.perf_counter()
    rw.Render()
    first = time.perf_counter() - t0
    times = []
    for _ in range(args.frames):
        t0 = time.perf_counter()
        rw.Render()
        rw.WaitForCompletion()
        times.append(time.perf_counter() - t0)
    w2i = vtkWindowToImageFilter()
    w2i.SetInput(rw)
    w2i.SetInputBufferTypeToRGB()
    w2i.ReadFrontBufferOff()
    w2i.Update()
    png = vtkPNGWriter()
    png.SetFileName(args.out)
    png.SetInputConnection(w2i.GetOutputPort())
    png.Write()
    print(json.dumps({
        "out": args.out,
        "vtk": vtkVersion.GetVTKVersion(),
        "volumes": len(built),
        "cut_voxels": [c for _i, _v, c in built],
        "light": light_kind,
        "step_mm": step,
        "size": [args.width, args.height],
        "first_frame_ms": round(first * 1e3, 1),
        "frame_ms_median": round(statistics.median(times) * 1e3, 1),
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
