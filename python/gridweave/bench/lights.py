"""``gridweave bench lights``: the lights' methods side by side in one run.

- Instant radiosity on ``cornell`` (256 VPLs, 512 x 512): interleaved over a 4 x 4 tile with the
  discontinuity filter against every pixel shading all 256 VPLs; the speed-up and the visible
  RMSE of the interleaved image against the ``all`` image.
- Soft shadows on ``soft-shadows`` at 16 light samples per pixel (512 x 512, Sobol' bases):
  interleaved (4 x 4 tile: 256 grids, 256 shadow maps of 4 texels per grid sample) against the
  accumulation buffer (16 grids, 16 shadow maps of 4 texels per pixel).

Each case is timed as the best of ``repeat`` rounds, the cases of a round one after the other.
"""

from __future__ import annotations

from typing import Any

from gridweave import metrics
from gridweave.bench import best_times
from gridweave.lights import radiosity
from gridweave.render import render


def lights_bench(quick: bool = False, repeat: int | None = None) -> dict[str, Any]:
    """Time both comparisons; ``rows`` for the text report.

    Examples
    --------
    >>> r = lights_bench(quick=True)
    >>> [row["case"] for row in r["rows"]][:2]
    ['radiosity all', 'radiosity interleaved+filter']
    """
    size = (96, 96) if quick else (512, 512)
    rounds = repeat if repeat is not None else (1 if quick else 3)
    rad = best_times({
        "all": lambda: radiosity("cornell", vpls=256, tile=4, method="all", filter="none", size=size),
        "interleaved": lambda: radiosity("cornell", vpls=256, tile=4, method="interleaved", size=size),
    }, rounds)
    soft = best_times({
        "accumulation": lambda: render("soft-shadows", "accumulation", spp=16, pattern="sobol", size=size),
        "interleaved": lambda: render("soft-shadows", "interleaved", spp=16, tile=4, pattern="sobol", size=size),
    }, rounds)
    vis = metrics.compare(rad["interleaved"].result, rad["all"].result, flip=False)["visible_rmse"]
    rows = [
        {"case": "radiosity all", "seconds": rad["all"].seconds},
        {"case": "radiosity interleaved+filter", "seconds": rad["interleaved"].seconds,
         "speedup_vs_all": rad["all"].seconds / rad["interleaved"].seconds, "visible_rmse_vs_all": vis},
        {"case": "soft shadows accumulation 16", "seconds": soft["accumulation"].seconds},
        {"case": "soft shadows interleaved 4x4", "seconds": soft["interleaved"].seconds,
         "ratio_vs_accumulation": soft["interleaved"].seconds / soft["accumulation"].seconds},
    ]
    return {"size": list(size), "repeat": rounds, "rows": rows}
