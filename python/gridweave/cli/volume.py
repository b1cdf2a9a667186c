"""``gridweave volume VOLUME``: render a volume by slicing, interleaved slicing or ray marching."""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from gridweave.errors import UsageError
from gridweave.layout import parse_size
from gridweave.volume import METHODS, OFFSETS, presets

EXAMPLE = "example: gridweave volume mlobb --planes 60 -o ml.png --metrics m.json"


def _triple(text: str, what: str, integer: bool = False) -> tuple[Any, Any, Any]:
    parts = text.replace("x", ",").split(",") if integer else text.split(",")
    try:
        vals = tuple(int(p) if integer else float(p) for p in parts)
    except ValueError:
        raise UsageError(f"{what} must be three {'integers' if integer else 'numbers'} like 1,2,3, "
                         f"got {text!r}") from None
    if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
        raise UsageError(f"{what} must be three finite numbers, got {text!r}")
    return vals  # type: ignore[return-value]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "volume", help="render a volume (texture slicing, interleaved slicing, ray marching)",
        description="Emission-absorption volume rendering of a file (NRRD, NIfTI-1, .npy/.npz, raw) or a "
                    "built-in (mlobb, phantom, mlobb:81). Interleaved slicing gives each pixel of an m x m "
                    "tile its own depth offset for the planes (Keller & Heidrich 2001, section 3.3).",
        epilog=EXAMPLE)
    p.add_argument("volume", help="a volume file or a built-in: mlobb, phantom (optionally name:N)")
    p.add_argument("-o", "--output", "--out", dest="out", required=True,
                   help="output image (.png, .exr or .npy; - for a PNG on standard output)")
    p.add_argument("--tf", default=None, help=f"transfer function: a preset ({', '.join(presets())}) "
                                              "or a file of 'value r g b alpha' lines")
    p.add_argument("--planes", type=int, default=60, help="number of planes P (default 60)")
    p.add_argument("--method", choices=METHODS, default="interleaved")
    p.add_argument("--tile", type=int, default=2, help="interleaving tile side m (default 2)")
    p.add_argument("--offsets", choices=OFFSETS, default="blue-noise",
                   help="1-D basis pattern of the depth offsets")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--size", default="512x512", help="image size WxH (default 512x512)")
    p.add_argument("--view", default="0,-1,0",
                   help="direction from the volume centre to the eye: X,Y,Z or anatomical words (anterior, "
                        "posterior, left, right, superior, inferior, joined with +) in the canonical RAS frame "
                        "(default 0,-1,0 = posterior)")
    p.add_argument("--up", default=None, help="image up direction, X,Y,Z or words (default superior = 0,0,1)")
    p.add_argument("--volume-index", type=int, default=None, metavar="K", help="the volume K of a 4-D file")
    p.add_argument("--json", action="store_true", help="print what was done (and the metrics) as JSON")
    p.add_argument("--projection", default="orthographic", help="orthographic or perspective[:FOV]")
    p.add_argument("--bits8", action="store_true", help="composite in an 8-bit framebuffer")
    p.add_argument("--window", default=None, help="LO,HI stored values mapped to 0 and 1 (default: data range)")
    p.add_argument("--dims", default=None, help="raw files: NX,NY,NZ")
    p.add_argument("--dtype", default=None, help="raw files: uint8, int16, uint16, float32, ...")
    p.add_argument("--byte-order", choices=("little", "big"), default="little", help="raw files")
    p.add_argument("--spacing", default=None, help="override the voxel spacing SX,SY,SZ")
    p.add_argument("--nan", choices=("error", "zero"), default="error", help="what to do with NaN voxels")
    p.add_argument("--metrics", default=None, help="write metrics against a reference to this JSON file")
    p.add_argument("--reference-planes", type=int, default=2048, help="planes of the reference (default 2048)")
    p.add_argument("--allow-external", action="store_true",
                   help="let a detached NRRD header name a data file outside its own folder")
    p.add_argument("--quiet", action="store_true")
    from gridweave.gpu import add_backend_argument

    add_backend_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from gridweave import volume as gv
    from gridweave.cli.progress import NativeBar, status
    from gridweave.io.atomic import atomic_path
    from gridweave.io.images import save_image
    from gridweave.io.orientation import direction

    size = parse_size(args.size)
    view = direction(args.view)
    up = direction(args.up) if args.up else None
    if args.planes < 1 or args.reference_planes < 1:
        raise UsageError("--planes and --reference-planes must be at least 1")
    if args.tile < 1:
        raise UsageError(f"--tile must be at least 1, got {args.tile}")
    window = None
    if args.window:
        try:
            lo, hi = (float(v) for v in args.window.split(","))
        except ValueError:
            raise UsageError(f"--window must be LO,HI, got {args.window!r}") from None
        window = (lo, hi)
    dims = _triple(args.dims, "--dims", integer=True) if args.dims else None
    spacing = _triple(args.spacing, "--spacing") if args.spacing else None
    out_ext = "png" if args.out == "-" else args.out.lower().rsplit(".", 1)[-1]
    if out_ext not in ("png", "exr", "npy"):
        raise UsageError(f"{args.out}: unknown image format; use .png, .exr or .npy")
    if args.metrics and args.metrics != "-" and not args.metrics.lower().endswith(".json"):
        raise UsageError(f"--metrics {args.metrics}: the file must end in .json")
    if args.out == "-" and (args.metrics == "-" or args.json):
        raise UsageError("standard output takes the image (-o -) or the JSON (--json, --metrics -), not both")
    status(f"loading {args.volume}", args.quiet)
    vol = gv.load_volume(args.volume, dims=dims, dtype=args.dtype, byte_order=args.byte_order,
                        spacing=spacing, window=window, nan=args.nan, volume_index=args.volume_index,
                        allow_external=args.allow_external)
    common: dict[str, Any] = dict(tf=args.tf, size=size, view=view, up=up, projection=args.projection,
                                  offsets=args.offsets, seed=args.seed, backend=args.backend)
    status(f"rendering {vol.dims[0]}x{vol.dims[1]}x{vol.dims[2]} with {args.planes} planes ({args.method})",
           args.quiet)
    with NativeBar("rendering", args.quiet) as bar:
        img = gv.render_volume(vol, planes=args.planes, method=args.method, tile=args.tile, bits8=args.bits8,
                               progress=bar, **common)
    metrics = None
    if args.metrics:
        from gridweave.metrics import compare

        status(f"rendering the reference with {args.reference_planes} planes", args.quiet)
        with NativeBar("reference", args.quiet) as bar:
            ref = gv.render_volume(vol, planes=args.reference_planes, method="slices", progress=bar, **common)
        m = compare(img, ref)
        metrics = {k: m[k] for k in ("rmse", "psnr", "flip", "flip_note", "visible_rmse", "neighbor_corr") if k in m}
        metrics.update(volume=vol.name, method=args.method, planes=args.planes, tile=args.tile,
                       reference_planes=args.reference_planes, bits8=args.bits8)
    save_image(args.out, img)
    if metrics is not None:
        with atomic_path(args.metrics) as tmp:
            tmp.write_text(json.dumps(metrics, indent=2, default=lambda o: float(np.asarray(o))))
    if args.json and args.out != "-":
        info = {"output": args.out, "volume": vol.name, "dims": list(vol.dims), "spacing": list(vol.spacing),
                "orientation": vol.meta.get("axcodes"), "view": list(view), "up": None if up is None else list(up),
                "method": args.method, "planes": args.planes, "tile": args.tile, "size": list(size),
                "metrics": metrics}
        print(json.dumps(info, default=lambda o: float(np.asarray(o))))
    elif not args.quiet and args.out != "-":
        print(f"wrote {args.out}" + (f" and {args.metrics}" if metrics is not None else ""))
    return 0
