"""Speed, measured in this run beside the peers on the same machine: the rasterizer's three
methods and Mesa's llvmpipe (OpenGL through moderngl) drawing the same triangles as an
accumulation buffer; plain and interleaved slicing against the number of planes (the cost of
the interleaving pass in equivalent planes); and VTK's ray-cast mapper at equal samples per ray.
Every comparison alternates its contestants in rounds and keeps each one's best round, so a
burst of load on a shared machine hits them alike. The numbers name the CPU and its load."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt

from gridweave.bench import machine, raster, volume
from gridweave.figures.claims import OURS, PAPER, claim, not_measured
from gridweave.io.atomic import atomic_path

FILE = "speed.json"
# "a few planes": the bound the interleaving overhead of volume slicing must stay under
FEW_PLANES = 3.0


def _cpu() -> str:
    m = machine()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    simd = "/".join(f.upper() for f in m["simd"] if f in ("avx2", "avx512f", "neon")) or "no AVX2"
    try:
        from gridweave import _native

        simd += f", kernels: {_native.build_info().get('simd') or 'portable'}"
    except (AttributeError, ImportError):
        pass
    return f"{m['cpu']} ({simd}), {m['cores']} cores, load {load:.1f}"


def make(out: Path, quick: bool = False, quiet: bool = True) -> dict[str, Any]:
    """Write ``speed.png`` and ``speed.json`` into ``out`` and return the numbers (with ``claims``).

    The benchmarks take tens of seconds, so the example only names the file (the report's tests
    run the figure).

    Examples
    --------
    >>> FILE, FEW_PLANES
    ('speed.json', 3.0)
    """
    cpu = _cpu()
    ras = _headline(raster.raster_bench(quick))
    vol, cam = volume._subject(None)
    planes = _planes_headline(volume.planes_bench(vol, cam, quick))
    vtk = _vtk_headline(volume.vtk_bench(vol, cam, quick))
    res: dict[str, Any] = {"machine": cpu, "raster": ras, "planes": planes, "vtk": vtk}
    res["claims"] = _claims(res, cpu)
    _plot(out, res)
    with atomic_path(out / FILE) as tmp:
        tmp.write_text(json.dumps(res, indent=2))
    return res


def _headline(r: dict[str, Any]) -> dict[str, Any]:
    """The rasterizer benchmark's timings of its main scene, and its settings."""
    rows = [x for x in r["rows"] if x.get("scene", r["scene"]) == r["scene"]
            and isinstance(x.get("seconds"), float) and math.isfinite(x["seconds"])]
    keep = ("scene", "size", "spp", "simd_path", "triangles", "load_average_1min", "llvmpipe")
    return {**{k: r[k] for k in keep if k in r}, "rows": rows}


# the columns of the VTK comparison the page shows (the bench's JSON has more: per-sample
# costs, the write floor, CPU times)
VTK_COLUMNS = ("samples_per_ray", "vtk_s", "raymarch_s", "slices_s", "interleaved_s",
               "raymarch_over_vtk", "slices_over_vtk", "interleaved_over_vtk", "image_rmse_vs_vtk")


# the columns of time against P the page shows (the bench's JSON has more: every overhead both
# from the best or median times and paired, wall and CPU)
PLANES_COLUMNS = ("planes", "plain_s", "interleaved_s", "interleaved_zero_s", "overhead_planes",
                  "overhead_planes_cpu_paired", "overhead_zero_planes_cpu_paired")


def _planes_headline(p: dict[str, Any]) -> dict[str, Any]:
    """Time against P: the timings and overheads per plane count, and the fitted line."""
    return {**p, "rows": [{k: row[k] for k in PLANES_COLUMNS if k in row} for row in p["rows"]]}


def _vtk_headline(v: dict[str, Any]) -> dict[str, Any]:
    """The VTK comparison's timings and ratios per number of samples, and its settings."""
    if not v.get("rows"):
        return v
    return {**v, "rows": [{k: row[k] for k in VTK_COLUMNS if k in row} for row in v["rows"]]}


def _row(r: dict[str, Any], what: str) -> int:
    return next(i for i, x in enumerate(r["rows"]) if x["what"].startswith(what))


def _claims(res: dict[str, Any], cpu: str) -> list[dict[str, Any]]:
    r, p = res["raster"], res["planes"]
    size = "x".join(str(v) for v in r["size"])
    acc, inter = _row(r, "accumulation"), _row(r, "interleaved 2x2")
    rows = [
        claim("Interleaving costs what the accumulation buffer costs (rasterizer)", PAPER, "speed", FILE, res,
              f"raster.rows.{inter}.seconds", versus_key=f"raster.rows.{acc}.seconds", at_most=1.1,
              label=f"interleaved 2x2, {r['spp']} spp, {size}, seconds",
              versus_label="accumulation buffer", note=f"within 10 %; {cpu}"),
    ]
    slow = max(p["rows"], key=lambda row: row["planes"])
    k = p["rows"].index(slow)
    rows.append(claim("Interleaving costs what the accumulation buffer costs (volume slicing)", PAPER, "speed",
                      FILE, res, f"planes.rows.{k}.interleaved_s", versus_key=f"planes.rows.{k}.plain_s",
                      at_most=1.1, label=f"interleaved slicing, {slow['planes']} planes, seconds",
                      versus_label="plain slicing", note=f"within 10 %; {cpu}"))
    rows.append(claim("The interleaving pass costs less than a few planes", PAPER, "speed", FILE, res,
                      "planes.mean_overhead_planes", versus=FEW_PLANES, at_most=1.0,
                      label="overhead, equivalent planes",
                      versus_label=f"a few = {FEW_PLANES:g} planes",
                      note=f"{Path(p['volume']).name}, mean over P = "
                           f"{', '.join(str(x['planes']) for x in p['rows'])}; {cpu}"))
    if isinstance(r.get("llvmpipe"), str):
        rows.append(not_measured("Faster than Mesa llvmpipe on this machine", OURS, "speed", r["llvmpipe"]))
    else:
        rows.append(claim("Faster than Mesa llvmpipe on this machine", OURS, "speed", FILE, res,
                          f"raster.rows.{_row(r, 'llvmpipe')}.seconds", versus_key=f"raster.rows.{inter}.seconds",
                          at_least=1.0,
                          label="llvmpipe 16-pass accumulation, seconds", versus_label="gridweave interleaved",
                          note=f"ratio = llvmpipe ÷ gridweave; {cpu}"))
    v = res["vtk"]
    if v.get("skipped"):
        rows.append(not_measured("Faster than VTK on this machine", OURS, "speed", "vtk not installed"))
    else:
        for i, row in enumerate(v["rows"]):
            for m, name in (("interleaved", "interleaved slicing"), ("raymarch", "ray marcher")):
                rows.append(claim(f"Faster than VTK on this machine ({name})", OURS, "speed", FILE, res,
                                  f"vtk.rows.{i}.vtk_s", versus_key=f"vtk.rows.{i}.{m}_s", at_least=1.0,
                                  label=f"vtkFixedPointVolumeRayCastMapper, {row['samples_per_ray']} samples, seconds",
                                  versus_label=f"gridweave {name}",
                                  note=f"ratio = VTK ÷ gridweave; {Path(v['volume']).name}; {cpu}"))
    return rows


def _plot(out: Path, res: dict[str, Any]) -> None:
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    r = res["raster"]
    timed = [row for row in r["rows"]
             if row["seconds"] == row["seconds"] and row.get("scene", r["scene"]) == r["scene"]]
    names = [row["what"].split(" (")[0] for row in timed]
    secs = [row["seconds"] for row in timed]
    axes[0].barh(names[::-1], secs[::-1], color="tab:blue")
    axes[0].set_xlabel("seconds (best round)")
    axes[0].set_title(f"rasterizer, {r['scene']} {r['size'][0]}x{r['size'][1]}, {r['spp']} spp", fontsize=9)
    axes[0].tick_params(labelsize=7)
    p = res["planes"]
    ps = [row["planes"] for row in p["rows"]]
    axes[1].plot(ps, [row["plain_s"] for row in p["rows"]], "o-", label="plain slicing")
    axes[1].plot(ps, [row["interleaved_s"] for row in p["rows"]], "s--", label="interleaved slicing 2x2")
    axes[1].set_xlabel("planes P")
    axes[1].set_ylabel("seconds")
    axes[1].set_title(f"{Path(p['volume']).name}, {p['size'][0]}x{p['size'][1]}: "
                      f"overhead {p['mean_overhead_planes']:.2f} planes", fontsize=9)
    axes[1].legend(fontsize=7)
    v = res["vtk"]
    if v.get("rows"):
        labels, vals = [], []
        for row in v["rows"]:
            for key, name in (("vtk_s", "VTK"), ("raymarch_s", "ray marcher"), ("slices_s", "plain slicing"),
                              ("interleaved_s", "interleaved slicing")):
                labels.append(f"{name}, {row['samples_per_ray']}")
                vals.append(row[key])
        axes[2].barh(labels[::-1], vals[::-1], color="tab:orange")
        axes[2].set_xlabel("seconds (best round)")
        axes[2].set_title("against VTK at equal samples per ray", fontsize=9)
        axes[2].tick_params(labelsize=7)
    else:
        axes[2].text(0.5, 0.5, "VTK not measured:\nvtk is not installed", ha="center", va="center")
        axes[2].axis("off")
    fig.suptitle(res["machine"], fontsize=9)
    fig.tight_layout()
    with atomic_path(out / "speed.png") as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)
