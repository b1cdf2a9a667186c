"""Figure 6 of the paper: volume renderings of real data without and with interleaving, side by
side, at 60 planes. By default the two scanned heads shipped in the package's
``data/volumes/`` (see its README: a CT and an MR, with their provenance and licences), and the
larger CThead when the shared data folder sits beside the checkout; ``inputs`` are other volume
files (NRRD, NIfTI-1, .npy/.npz, raw with a size in its name) or built-ins. Each pair carries
``gridweave.metrics.compare`` numbers against a many-plane reference, and the paper's 8-bit
framebuffer claim (60 interleaved planes against 120 plain ones) is measured on each volume."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt

from gridweave import volume as gv
from gridweave.bench import DATA as SHARED
from gridweave.cli.progress import track
from gridweave.figures.fig5 import planes_claim
from gridweave.io.atomic import atomic_path
from gridweave.io.images import linear_to_srgb
from gridweave.io.orientation import direction, unoriented_framing
from gridweave.metrics import compare

KEYS = ("rmse", "psnr", "flip", "visible_rmse", "neighbor_corr")
# inside the package, so that a wheel carries them too
SHIPPED = Path(__file__).resolve().parents[1] / "data" / "volumes"
# Files that say how they lie (NIfTI, NRRD with space directions) are loaded into the
# canonical RAS frame: one anatomical view for all of them.
VIEW, UP = "right", "superior"


def default_inputs() -> list[str]:
    """The volumes figure 6 renders without inputs: the shipped heads, CThead when present, else
    the synthetic phantom (a source tree without its data folder).

    Examples
    --------
    >>> [Path(p).name for p in default_inputs()][:2]
    ['headsq.nrrd', 'FLAIR.nii.gz']
    """
    found = [str(p) for p in (SHIPPED / "headsq.nrrd", SHIPPED / "FLAIR.nii.gz", SHARED / "CThead.nhdr")
             if p.exists()]
    return found or ["phantom"]


def make(out: Path, quick: bool = False, quiet: bool = True, inputs: list[str] | None = None,
         planes: int = 60, size: int | None = None) -> dict[str, Any]:
    """Write ``fig6.png`` and ``fig6.json`` into ``out`` and return the numbers."""
    names = list(inputs) if inputs else default_inputs()
    n = size or (128 if quick else 512)
    ref_p = 512 if quick else 2048
    res: dict[str, Any] = {"planes": planes, "size": [n, n], "tile": 2, "reference_planes": ref_p, "volumes": {}}
    fig, axes = plt.subplots(len(names), 3, figsize=(10.5, 3.6 * len(names)), squeeze=False)
    claims = []
    for row, name in enumerate(track(names, "figure 6", quiet)):
        vol = gv.load_volume(name)
        stem = Path(name).name.split(".")[0].split(":")[0]
        view, up = (direction(VIEW), direction(UP)) if vol.meta.get("oriented") else \
            unoriented_framing(name) or ((0.0, -1.0, 0.0), None)
        common: dict[str, Any] = dict(size=(n, n), view=view, up=up)
        ref = gv.render_volume(vol, planes=ref_p, method="slices", **common)
        entry: dict[str, Any] = {"source": name if not Path(name).exists() else Path(name).name,
                                 "dims": list(vol.dims), "spacing": list(vol.spacing), "tf": vol.tf,
                                 "view": list(view), "bits8": {}}
        for col, method in enumerate(("slices", "interleaved")):
            img = gv.render_volume(vol, planes=planes, method=method, tile=2, **common)
            m = compare(img, ref)
            entry[method] = {k: float(m[k]) for k in KEYS}
            ax = axes[row, col]
            ax.imshow(linear_to_srgb(img[..., :3]), interpolation="nearest")
            ax.set_title(f"{stem}: {method}, P={planes}\nvis.RMSE {m['visible_rmse']:.4f}, "
                         f"FLIP {m['flip']:.3f}", fontsize=8)
            ax.axis("off")
        axes[row, 2].imshow(linear_to_srgb(ref[..., :3]), interpolation="nearest")
        axes[row, 2].set_title(f"{stem}: reference, P={ref_p}\n{'x'.join(map(str, vol.dims))} voxels", fontsize=8)
        axes[row, 2].axis("off")
        # the paper's 8-bit framebuffer: 60 interleaved planes against 120 plain ones
        for method, p in (("slices", 120), ("interleaved", 60)):
            img = gv.render_volume(vol, planes=p, method=method, tile=2, bits8=True, **common)
            m = compare(img, ref)
            entry["bits8"][method] = {str(p): {k: float(m[k]) for k in KEYS}}
        res["volumes"][stem] = entry
        claims.append(planes_claim("6", "fig6.json", res, stem, prefix=f"volumes.{stem}."))
    res["claims"] = claims
    fig.tight_layout()
    with atomic_path(out / "fig6.png") as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)
    with atomic_path(out / "fig6.json") as tmp:
        tmp.write_text(json.dumps(res, indent=2))
    return res
