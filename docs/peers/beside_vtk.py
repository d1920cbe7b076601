#!/usr/bin/env python3
r"""lumivol's `bench` and VTK's `vtk_bench.py` in one run, on the same volume, camera, step
and image size, with the ratios the speed issue asks for. A peer check, never part of
lumivol's tests or CI. Needs VTK in a virtual environment outside the repo
(`../shared/peers/README.md`):

    python3 -m venv ../.venv-vtk && ../.venv-vtk/bin/pip install vtk==9.7.1 numpy nibabel
    cargo build --release
    python3 docs/peers/beside_vtk.py [--size 512x384] [--frames 3] [--out beside-vtk.md]

Three comparisons, each lumivol against what VTK does closest to it:
- Phong on the MNI T1 against VTK's Phong (`--mode phong --volumes t1`);
- L1 (shadow rays) on the T1 against VTK's volumetric scattering at full reach
  (`--mode scatter --blend 1 --reach 1`: shadow rays to the unit cube's diagonal);
- L2 on the T1 + the white-matter map (two volumes) against VTK's two-volume path
  (`vtkMultiVolume`, which shades with its headlight only and casts no shadow rays).

Both sides use VTK's start pose (`../shared/peers/README.md`; lumivol's camera file is
`docs/peers/t1-vtk-camera.json`), the primary step `--step` in mm (VTK's sample
distance), and the size. Transfer functions are each program's own for the T1 (VTK's
harness preset, lumivol's `mri-t1` preset from its automatic window), so the matter
each ray crosses before it stops differs a little. VTK turns the camera by 360°/frames
each frame; lumivol renders the start pose every frame. lumivol's times are GPU
timestamps (`ms_median`), VTK's the wall time of Render() + glFinish
(`frame_ms_median`); both are medians over `--frames` after `--warmup`.

Prints one JSON line per run and the markdown table, which `--out` also writes.
"""

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
MNI = "mni_icbm152_{}_tal_nlin_sym_09a_converted.nii.gz"
GOAL = 5.0


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--vtk-python", default=os.path.join(REPO, "..", ".venv-vtk", "bin", "python"))
    p.add_argument("--vtk-bench", default=os.path.join(REPO, "..", "shared", "peers", "vtk_bench.py"))
    p.add_argument("--lumivol", default=os.path.join(REPO, "target", "release", "lumivol"))
    p.add_argument("--data-dir", default=os.path.join(REPO, "..", "shared", "data", "mni152"))
    p.add_argument("--size", default="512x384", help="image size WxH")
    p.add_argument("--step", type=float, default=1.0, help="primary step (mm)")
    p.add_argument("--frames", type=int, default=3)
    p.add_argument("--warmup", type=int, default=1)
    p.add_argument("--out", default=None, help="also write the markdown table here")
    a = p.parse_args()
    w, _, h = a.size.partition("x")
    if not (w.isdigit() and h.isdigit() and int(w) > 0 and int(h) > 0):
        p.error(f"--size: {a.size!r} is not WxH with W, H ≥ 1")
    if not (a.step > 0 and a.step < 1e3) or a.frames < 1 or a.warmup < 0:
        p.error("--step must be in (0, 1000) mm, --frames ≥ 1, --warmup ≥ 0")
    for what, path in [("--vtk-python", a.vtk_python), ("--vtk-bench", a.vtk_bench),
                       ("--lumivol", a.lumivol)]:
        if not os.path.exists(path):
            p.error(f"{what}: {path} does not exist")
    for v in ["t1", "wm"]:
        f = os.path.join(a.data_dir, MNI.format(v))
        if not os.path.exists(f):
            p.error(f"--data-dir: {f} does not exist")
    return a


def scene_file(folder, a, volumes):
    """A lumivol scene of the MNI `volumes` from VTK's start pose."""
    with open(os.path.join(HERE, "t1-vtk-camera.json")) as f:
        camera = json.load(f)["camera"]
    scene = {
        "volumes": [{"path": os.path.abspath(os.path.join(a.data_dir, MNI.format(v)))}
                    for v in volumes],
        "camera": camera,
    }
    path = os.path.join(folder, "-".join(volumes) + ".json")
    with open(path, "w") as f:
        json.dump(scene, f)
    return path


def run_json(cmd, env=None):
    """Runs `cmd`, returns its stdout's JSON lines; fails loudly with its stderr."""
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if r.returncode != 0:
        sys.exit(f"beside_vtk: {' '.join(cmd)} failed ({r.returncode}):\n{r.stderr}")
    lines = [json.loads(l) for l in r.stdout.splitlines() if l.startswith("{")]
    if not lines:
        sys.exit(f"beside_vtk: {' '.join(cmd)} printed no JSON:\n{r.stdout}\n{r.stderr}")
    return lines


def lumivol(a, scene, methods):
    cmd = [a.lumivol, "bench", scene, "--methods", ",".join(methods), "--size", a.size,
           "--frames", str(a.frames), "--warmup", str(a.warmup), "--step-mm", str(a.step)]
    out = {}
    for d in run_json(cmd):
        print(json.dumps({"lumivol": d}))
        out[d["method"]] = d
    return out


def vtk(a, extra):
    cmd = [a.vtk_python, a.vtk_bench, "--data-dir", a.data_dir, "--size", a.size,
           "--frames", str(a.frames), "--warmup", str(a.warmup),
           "--sample-distance", str(a.step)] + extra
    d = run_json(cmd)[-1]
    print(json.dumps({"vtk": d}))
    return d


def main():
    a = parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        t1 = lumivol(a, scene_file(tmp, a, ["t1"]), ["phong", "l1"])
        pair = lumivol(a, scene_file(tmp, a, ["t1", "wm"]), ["l2"])
    rows = [
        ("Phong, T1", t1["phong"], vtk(a, ["--mode", "phong", "--volumes", "t1"]),
         "Phong"),
        ("L1 shadows, T1", t1["l1"],
         vtk(a, ["--mode", "scatter", "--blend", "1.0", "--reach", "1.0", "--volumes", "t1"]),
         "volumetric scattering, reach 1"),
        ("L2, T1 + WM", pair["l2"], vtk(a, ["--mode", "phong", "--volumes", "t1,wm"]),
         "two-volume Phong (headlight, no shadows)"),
    ]
    adapter = t1["phong"]["adapter"]
    table = [
        f"Measured {datetime.date.today()} on {platform.node()} ({os.cpu_count()} CPUs, "
        f"{platform.machine()}): lumivol on {adapter}, VTK {rows[0][2]['vtk_version']} on "
        f"{rows[0][2]['gl_renderer']}; {a.size}, step {a.step} mm, medians of {a.frames} "
        f"frames after {a.warmup} warm-up.",
        "",
        "| lumivol | ms | VTK | ms | lumivol speed / VTK's | goal |",
        "|---|---|---|---|---|---|",
    ]
    for name, lv, vt, vname in rows:
        ratio = vt["frame_ms_median"] / lv["ms_median"]
        met = "met" if ratio >= GOAL else "not met"
        table.append(f"| {name} | {lv['ms_median']:.0f} | {vname} | "
                     f"{vt['frame_ms_median']:.0f} | {ratio:.2f}× | ≥ {GOAL:.0f}×: {met} |")
    text = "\n".join(table) + "\n"
    print(text)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
