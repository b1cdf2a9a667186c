"""``gridweave bench volume``: volume rendering speed and memory, measured side by side in one run.

1. Time against P for plain and interleaved slicing at 512 x 512 of the volume given, else CThead
   from :data:`gridweave.bench.DATA`, else the synthetic phantom when that is absent, and the
   interleaving overhead in equivalent planes: (t_interleaved(P) - t_plain(P)) / (seconds per
   plane), seconds per plane from a least-squares line through the plain timings; from the best
   wall times and, steadier on a shared machine, from the median process CPU times. Also the same
   for interleaved slicing with every depth offset 0 (the samples of plain slicing through the
   class packets), which tells the cost of the packets from that of the offsets' voxel footprint.
   The ``*_paired`` overheads take the same difference render by render instead: the median over
   the rounds of (interleaved - plain) within one round (the cases alternate their order from
   round to round), divided by the same seconds per plane; a load that drifts between rounds
   cancels out of each pair, which it does not from the difference of two separate bests or
   medians.
2. Against VTK's vtkFixedPointVolumeRayCastMapper (pip ``vtk``, a development dependency) on
   the same volume, image size, transfer function (no shading) and samples per ray (VTK's sample
   distance = our plane spacing), with as many threads as gridweave's (one per core), VTK and
   gridweave alternating in every round. Each time is also given per nominal sample (W x H x P),
   beside the floor of the machine: writing the final float32 RGBA image once at the measured
   memory write bandwidth. The SIMD path of the kernels is in the machine record and the rows.
3. Peak resident memory of a 512 x 512 render of a 256^3 volume, in a fresh process, against 4x
   the volume's size as float32.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from gridweave import _native
from gridweave import volume as gv
from gridweave.bench import DATA, best_times
from gridweave.bench.raster import write_bandwidth
from gridweave.io.orientation import unoriented_framing


def _subject(volume: gv.Volume | str | os.PathLike[str] | None,
             camera: dict[str, Any] | None = None) -> tuple[gv.Volume, dict[str, Any]]:
    """The given volume, else CThead from the shared data, else the phantom; seen from -y (or as
    :data:`~gridweave.io.orientation.UNORIENTED` frames it), unless ``camera``'s ``view`` and
    ``up`` say otherwise."""
    ct = DATA / "CThead.nhdr"
    if volume is not None:
        vol = volume if isinstance(volume, gv.Volume) else gv.load_volume(volume)
    elif ct.exists():
        vol = gv.load_volume(ct)
    else:
        # said out loud: numbers of the phantom are not comparable with those of CThead
        warnings.warn(f"{ct} not found: benchmarking the built-in phantom (--volume FILE for real data)",
                      stacklevel=2)
        vol = gv.load_volume("phantom:256")
    framing = None if vol.meta.get("oriented") else unoriented_framing(vol.name)
    view, up = framing or ((0.0, -1.0, 0.0), None)
    cam: dict[str, Any] = {"view": view, "up": up}
    cam.update({k: v for k, v in (camera or {}).items() if v is not None})
    return vol, cam


def _cpu_times(cases: dict[str, Any], repeat: int) -> dict[str, tuple[list[float], list[float]]]:
    """The wall and process CPU times of each case in every round, the cases alternating in every
    round (forwards, then backwards, so that no case always follows the same one). CPU time (all
    threads) holds up better than wall time on a machine shared with other work: it leaves out
    the time the threads wait for a core."""
    wall: dict[str, list[float]] = {k: [] for k in cases}
    cpu: dict[str, list[float]] = {k: [] for k in cases}
    keys = list(cases)
    for r in range(repeat):
        for k in keys if r % 2 == 0 else keys[::-1]:
            t, c = time.perf_counter(), time.process_time()
            cases[k]()
            cpu[k].append(time.process_time() - c)
            wall[k].append(time.perf_counter() - t)
    return {k: (wall[k], cpu[k]) for k in cases}


def planes_bench(vol: gv.Volume, cam: dict[str, Any], quick: bool) -> dict[str, Any]:
    """Time against P, plain and interleaved, and the overhead in equivalent planes (from the
    best wall times and from the median CPU times; ``*_paired``: from the median of the
    per-round differences)."""
    size = (256, 256) if quick else (512, 512)
    ps = (15, 30, 60) if quick else (30, 60, 120, 240)
    repeat = 3 if quick else 15
    # "interleaved_zero": the same classes and packets with every depth offset 0, so the same
    # samples (and image) as plain slicing: what is left over plain slicing is the cost of the
    # class packets, not of the voxels the offsets add to the footprint
    cases = {"plain": {"method": "slices"}, "interleaved": {"method": "interleaved"},
             "interleaved_zero": {"method": "interleaved", "offsets": "zero"}}
    def render(p: int, kw: dict[str, Any]) -> Any:
        return lambda: gv.render_volume(vol, planes=p, tile=2, size=size, **kw, **cam)

    samples = {p: _cpu_times({k: render(p, kw) for k, kw in cases.items()}, repeat) for p in ps}
    return {"volume": vol.name, "size": list(size), **overheads(samples)}


def overheads(samples: dict[int, dict[str, tuple[list[float], list[float]]]]) -> dict[str, Any]:
    """The rows of :func:`planes_bench` from the times of every round (P -> case -> (wall times,
    CPU times), the rounds in order): best wall and median CPU time per case, seconds per plane
    (the least-squares line through plain slicing's), and the interleaving overheads in
    equivalent planes, from those times and (``*_paired``) from the median of the per-round
    differences."""
    rows: list[dict[str, Any]] = []
    for p, b in samples.items():
        row: dict[str, Any] = {"planes": p}
        for k, (wall, cpu) in b.items():
            row[f"{k}_s"], row[f"{k}_cpu_s"] = min(wall), float(np.median(cpu))
        rows.append(row)
    res: dict[str, Any] = {"rows": rows}
    for kind, suffix, at in (("wall", "_s", 0), ("cpu", "_cpu_s", 1)):
        slope, intercept = np.polyfit([r["planes"] for r in rows], [r["plain" + suffix] for r in rows], 1)
        key = "overhead_planes" if kind == "wall" else "overhead_planes_cpu"
        for r in rows:
            b = samples[r["planes"]]
            for case, name in (("interleaved", key), ("interleaved_zero", key.replace("overhead", "overhead_zero"))):
                r[name] = float((r[case + suffix] - r["plain" + suffix]) / slope)
                # the same difference within each round (a drifting load cancels out of a pair)
                r[name + "_paired"] = float(np.median(np.subtract(b[case][at], b["plain"][at])) / slope)
        res["seconds_per_plane" if kind == "wall" else "cpu_seconds_per_plane"] = float(slope)
        res["fixed_seconds" if kind == "wall" else "fixed_cpu_seconds"] = float(intercept)
        res["mean_" + key] = float(np.mean([r[key] for r in rows]))
        res["mean_" + key + "_paired"] = float(np.mean([r[key + "_paired"] for r in rows]))
    return res


def _threads() -> int:
    """The threads gridweave renders with: rayon's default, one per core this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _vtk_setup(vol: gv.Volume, tf: np.ndarray, cam: dict[str, Any], size: tuple[int, int],
               planes: int) -> tuple[Any, Any, Any]:
    """VTK's pipeline for the same picture: (render, grab the 8-bit RGB image, finalize)."""
    import vtk
    from vtk.util import numpy_support

    nx, ny, nz = vol.dims
    sp = vol.spacing
    img = vtk.vtkImageData()
    img.SetDimensions(nx, ny, nz)
    img.SetSpacing(*sp)
    img.SetOrigin(*[-(n - 1) / 2 * s for n, s in zip(vol.dims, sp, strict=True)])
    # VTK gets the voxels in their stored type, as we keep them: 8- and 16-bit data is its
    # mapper's native fast path (given float32 instead it takes 1.1-1.3x as long on CThead), and
    # the transfer function's points are moved from the window's [0, 1] onto the stored values.
    if vol.data.dtype in (np.uint8, np.uint16, np.int16):
        arr = numpy_support.numpy_to_vtk(np.ascontiguousarray(vol.data).ravel(), deep=1)
        lo, hi = (float(w) for w in vol.window)
    else:
        arr = numpy_support.numpy_to_vtk(vol.normalised().ravel(), deep=1, array_type=vtk.VTK_FLOAT)
        lo, hi = 0.0, 1.0
    img.GetPointData().SetScalars(arr)
    ctf, otf = vtk.vtkColorTransferFunction(), vtk.vtkPiecewiseFunction()
    for v, r, g, b, a in tf:
        ctf.AddRGBPoint(lo + float(v) * (hi - lo), float(r), float(g), float(b))
        otf.AddPoint(lo + float(v) * (hi - lo), float(a))
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(ctf)
    prop.SetScalarOpacity(otf)
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOff()
    prop.SetScalarOpacityUnitDistance(min(sp))  # our opacities are per smallest voxel spacing
    half = np.array([(n - 1) / 2 * s for n, s in zip(vol.dims, sp, strict=True)])
    view = np.asarray(cam["view"], float)
    view /= np.linalg.norm(view)
    depth = 2 * float(np.abs(view) @ half)
    mapper = vtk.vtkFixedPointVolumeRayCastMapper()
    mapper.SetInputData(img)
    mapper.SetAutoAdjustSampleDistances(0)
    mapper.SetLockSampleDistanceToInputSpacing(0)
    mapper.SetSampleDistance(depth / planes)
    mapper.SetInteractiveSampleDistance(depth / planes)
    mapper.SetImageSampleDistance(1.0)
    mapper.SetNumberOfThreads(_threads())  # vtkMultiThreader's default is the core count too
    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    ren = vtk.vtkRenderer()
    ren.AddVolume(volume)
    ren.SetBackground(0, 0, 0)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(*size)
    win.AddRenderer(ren)
    c = ren.GetActiveCamera()
    c.ParallelProjectionOn()
    c.SetFocalPoint(0, 0, 0)
    radius = float(np.linalg.norm(half))
    c.SetPosition(*(view * radius * 4))
    up = cam.get("up") or (0.0, 0.0, 1.0)
    c.SetViewUp(*up)
    c.SetParallelScale(radius * size[1] / min(size))
    ren.ResetCameraClippingRange()
    win.Render()  # first render builds the mapper's tables

    def render() -> None:
        volume.Modified()
        win.Render()

    def grab() -> np.ndarray:
        g = vtk.vtkWindowToImageFilter()
        g.SetInput(win)
        g.SetInputBufferTypeToRGB()
        g.Update()
        out = g.GetOutput()
        pix = numpy_support.vtk_to_numpy(out.GetPointData().GetScalars()).reshape(size[1], size[0], 3)[::-1]
        return pix.astype(np.float32) / 255

    return render, grab, win.Finalize


def vtk_bench(vol: gv.Volume, cam: dict[str, Any], quick: bool) -> dict[str, Any]:
    """gridweave's renderers against vtkFixedPointVolumeRayCastMapper at equal samples per ray."""
    try:
        import vtk  # noqa: F401
    except ImportError:
        return {"skipped": "pip install vtk to compare against vtkFixedPointVolumeRayCastMapper", "rows": []}
    size = (256, 256) if quick else (512, 512)
    repeat = 3 if quick else 7
    tf = gv.transfer_function(vol.tf)
    bandwidth = write_bandwidth(64 << 20 if quick else 256 << 20)
    floor = size[0] * size[1] * 16 / bandwidth  # the float32 RGBA image, written once
    simd = _native.build_info().get("simd")
    rows = []
    for p in ((60,) if quick else (60, 120, 240)):
        vtk_render, vtk_grab, vtk_close = _vtk_setup(vol, tf, cam, size, p)
        methods = ("raymarch", "slices", "interleaved")
        fs = {m: (lambda p=p, m=m: gv.render_volume(vol, planes=p, method=m, tile=2, size=size, **cam))
              for m in methods}
        b = {k: v.seconds for k, v in best_times({"vtk": vtk_render, **fs}, repeat).items()}
        tv, vimg = b["vtk"], vtk_grab()
        vtk_close()
        nominal = size[0] * size[1] * p
        row: dict[str, Any] = {"samples_per_ray": p, "simd_path": simd, "threads": _threads(), "vtk_s": tv,
                               "vtk_ns_per_sample": tv / nominal * 1e9}
        for m in methods:
            row[f"{m}_s"] = b[m]
            row[f"{m}_ns_per_sample"] = b[m] / nominal * 1e9
            row[f"{m}_over_vtk"] = b[m] / tv
        row["floor_s"] = floor
        # VTK's 8-bit framebuffer holds the composited colours as they are (no sRGB step)
        img = gv.render_volume(vol, planes=p, method="raymarch", tile=1, size=size, **cam)
        row["image_rmse_vs_vtk"] = float(np.sqrt(np.mean((np.clip(img[..., :3], 0, 1) - vimg) ** 2)))
        rows.append(row)
    return {"volume": vol.name, "size": list(size), "simd_path": simd, "threads": _threads(),
            "write_bandwidth_GBps": bandwidth / 1e9, "floor_seconds": floor, "rows": rows}


_RSS_CHILD = r"""
import sys
from gridweave import volume as gv

def hwm():  # peak RSS of this process image (VmHWM; ru_maxrss would carry the parent's over exec)
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) * 1024
    raise OSError("no VmHWM in /proc/self/status")

base = hwm()
n = int(sys.argv[1]); path = sys.argv[2]
vol = gv.load_volume(path) if path != "-" else gv.load_volume(f"phantom:{n}")
loaded = hwm()
img = gv.render_volume(vol, planes=256, method="interleaved", tile=2, size=(512, 512), view=(0.3, -1, 0.4))
print(base, loaded, hwm(), vol.nbytes_float32)
"""


def memory_bench(quick: bool) -> dict[str, Any]:
    """Peak RSS of a fresh process that loads a 256^3 volume and renders it at 512 x 512."""
    n = 128 if quick else 256
    rows = []
    with tempfile.TemporaryDirectory() as d:
        raw = Path(d) / f"v_{n}x{n}x{n}_uint8.raw"
        rng = np.random.default_rng(0)
        (rng.integers(0, 256, size=n**3, dtype=np.uint8)).tofile(raw)
        raw16 = Path(d) / f"v_{n}x{n}x{n}_uint16.raw"
        (rng.integers(0, 4096, size=n**3, dtype=np.uint16)).tofile(raw16)
        for label, path in (("built-in phantom", "-"), ("uint8 raw file", str(raw)),
                            ("uint16 raw file", str(raw16))):
            r = subprocess.run([sys.executable, "-c", _RSS_CHILD, str(n), path], capture_output=True, text=True,
                               check=True, env={**os.environ, "PYTHONWARNINGS": "ignore"})
            base, loaded, peak, vbytes = (int(v) for v in r.stdout.split())
            rows.append({"source": label, "side": n, "volume_f32_MiB": vbytes / 2**20,
                         "baseline_MiB": base / 2**20, "after_load_MiB": loaded / 2**20,
                         "peak_MiB": peak / 2**20, "peak_over_volume": peak / vbytes,
                         "peak_above_baseline_over_volume": (peak - base) / vbytes})
    return {"rows": rows}


def volume_bench(quick: bool = False, volume: gv.Volume | str | os.PathLike[str] | None = None,
                 view: tuple[float, float, float] | None = None,
                 up: tuple[float, float, float] | None = None) -> dict[str, Any]:
    """Every volume benchmark on ``volume`` (default: see the module docstring), seen from ``view``
    with ``up`` up when given; ``rows`` flattens them for the text report."""
    vol, cam = _subject(volume, {"view": view, "up": up})
    res: dict[str, Any] = {"camera": cam, "planes": planes_bench(vol, cam, quick), "vtk": vtk_bench(vol, cam, quick),
                           "memory": memory_bench(quick)}
    rows: list[dict[str, Any]] = []
    for part in ("planes", "vtk", "memory"):
        for r in res[part]["rows"]:
            rows.append({"part": part, **r})
    res["rows"] = rows
    return res


if __name__ == "__main__":
    print(json.dumps(volume_bench(quick="--quick" in sys.argv), indent=2))
