"""``gridweave bench WHAT``: speed as ratios measured side by side in one run."""

from __future__ import annotations

import argparse
import json
import platform
import time
from collections.abc import Callable
from typing import Any

import numpy as np

# name -> (module, function, description); each function takes quick and returns {"rows": [...]}
BENCHES: dict[str, tuple[str, str, str]] = {
    "patterns": ("gridweave.bench_suite", "patterns_bench",
                 "blue-noise and fpo generation against a SciPy Voronoi Lloyd loop"),
    "periodogram": ("gridweave.bench_suite", "periodogram_bench",
                    "matrix-product periodogram against a direct per-frequency loop"),
    "raster": ("gridweave.bench_raster", "raster_bench",
               "rasterizer methods at 16 spp on star-triangles 1024x1024, and llvmpipe (moderngl)"),
    "interchange": ("gridweave.bench_product", "interchange_bench", "point-set formats: utk .bin against text"),
    "export": ("gridweave.bench_product", "export_bench", "tile export in every shader/texture format"),
    "volume": ("gridweave.bench_volume", "volume_bench",
               "slicing time vs planes, interleaving overhead, vtkFixedPointVolumeRayCastMapper, peak RSS"),
}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="benchmarks (ratios measured in one run)",
                       description="Benchmarks: " + "; ".join(f"{k}: {v[2]}" for k, v in BENCHES.items()),
                       epilog="example: gridweave bench periodogram --json")
    p.add_argument("what", choices=[*BENCHES, "all"])
    p.add_argument("--json", action="store_true")
    p.add_argument("--quick", action="store_true", help="smaller sizes")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def timed(f: Callable[[], Any], repeat: int = 1) -> tuple[float, Any]:
    """Best wall time of ``repeat`` calls and the last result."""
    best, res = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        res = f()
        best = min(best, time.perf_counter() - t)
    return best, res


def machine() -> dict[str, Any]:
    """The CPU model, core count and versions, for the benchmark record."""
    import os

    cpu = platform.processor() or platform.machine()
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "numpy": np.__version__, "platform": platform.platform()}


def run(args: argparse.Namespace) -> int:
    import importlib

    from gridweave.cli.progress import track

    out: dict[str, Any] = {"machine": machine()}
    names = list(BENCHES) if args.what == "all" else [args.what]
    for name in track(names, "benchmarks", quiet=args.json or args.quiet):
        module, func, _ = BENCHES[name]
        out[name] = getattr(importlib.import_module(module), func)(quick=args.quick)
    if args.json:
        print(json.dumps(out, indent=2, default=lambda o: float(o) if isinstance(o, np.floating) else str(o)))
    else:
        for name in names:
            print(f"== {name}")
            for row in out[name]["rows"]:
                print("  " + "  ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()))
    return 0
