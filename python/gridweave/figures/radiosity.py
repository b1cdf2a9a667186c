"""Instant radiosity on ``cornell`` with 256 virtual point lights at equal per-pixel cost: all
256 VPLs in every pixel (the cost reference), the accumulation buffer (the same 16 VPLs in every
pixel), interleaved (the 256 VPLs split over the 16 pixel classes of a 4 x 4 tile) and
interleaved + the discontinuity filter; each with its render time and its error against
``all``."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from gridweave import metrics
from gridweave.figures.claims import PAPER, claim
from gridweave.io.atomic import atomic_path
from gridweave.lights import radiosity

VPLS, TILE = 256, 4
CASES: dict[str, dict[str, Any]] = {
    "all": {"method": "all", "filter": "none", "label": f"all {VPLS} VPLs per pixel"},
    "accumulation": {"method": "accumulation", "filter": "none", "label": f"accumulation, {VPLS // TILE**2} VPLs"},
    "interleaved": {"method": "interleaved", "filter": "none",
                    "label": f"interleaved {TILE}x{TILE}, {VPLS // TILE**2} VPLs per pixel"},
    "interleaved_filtered": {"method": "interleaved", "filter": "discontinuity",
                             "label": "interleaved + discontinuity filter"},
}


def make(out: Path, quick: bool = False, quiet: bool = True) -> dict[str, Any]:
    """Write ``radiosity.png`` / ``radiosity.json`` into ``out`` and return the numbers.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> res = make(pathlib.Path(tempfile.mkdtemp()), quick=True)
    >>> res["cases"]["interleaved_filtered"]["visible_rmse"] < res["cases"]["accumulation"]["visible_rmse"]
    True
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gridweave.io.images import linear_to_srgb, save_image

    size = (96, 96) if quick else (512, 512)
    images: dict[str, np.ndarray] = {}
    res: dict[str, Any] = {"scene": "cornell", "size": list(size), "vpls": VPLS, "tile": TILE, "cases": {}}
    for name, c in CASES.items():
        t = time.perf_counter()
        images[name] = radiosity("cornell", vpls=VPLS, tile=TILE, method=c["method"], filter=c["filter"], size=size)
        res["cases"][name] = {"method": c["method"], "filter": c["filter"], "seconds": time.perf_counter() - t}
    for name, img in images.items():
        m = metrics.compare(img, images["all"], flip=False)
        res["cases"][name].update({k: m[k] for k in ("rmse", "visible_rmse", "neighbor_corr")})
        save_image(out / f"radiosity_{name}.png", img)
    fig, axes = plt.subplots(1, len(images), figsize=(3.4 * len(images), 3.9))
    for ax, (name, img) in zip(axes, images.items(), strict=True):
        ax.imshow(linear_to_srgb(np.clip(img[..., :3], 0, 1)), interpolation="nearest")
        r = res["cases"][name]
        ax.set_title(f"{CASES[name]['label']}\n{r['seconds']:.2f} s, visible RMSE {r['visible_rmse']:.4f}", fontsize=8)
        ax.axis("off")
    fig.suptitle(f"Instant radiosity, cornell {size[0]}x{size[1]}, {VPLS} VPLs, equal cost per pixel")
    fig.tight_layout(rect=(0, 0, 1, 0.92))
    with atomic_path(out / "radiosity.png") as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    c = res["cases"]
    res["claims"] = [claim("Interleaved VPLs + discontinuity filter beat the accumulation buffer at equal cost",
                           PAPER, "radiosity", "radiosity.json", res,
                           "cases.interleaved_filtered.visible_rmse", versus_key="cases.accumulation.visible_rmse",
                           at_most=1.0, label="interleaved + filter: visible RMSE against all",
                           versus_label="accumulation buffer",
                           note=f"§3.4 (and Wald et al. 2002); cornell {size[0]}x{size[1]}, {VPLS} VPLs, tile {TILE}; "
                                f"{c['all']['seconds'] / c['interleaved_filtered']['seconds']:.1f}x faster than all")]
    with atomic_path(out / "radiosity.json") as tmp:
        tmp.write_text(json.dumps(res, indent=2))
    return res
