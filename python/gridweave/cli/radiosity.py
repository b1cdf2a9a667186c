"""``gridweave radiosity SCENE --vpls 256 --tile 4 --method {all,accumulation,interleaved}
--filter {discontinuity,none} --size 512x512 -o out.png [--metrics m.json]``."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from gridweave.cli.progress import NativeBar, status
from gridweave.errors import UsageError
from gridweave.lights import DEFAULT_CLAMP, RADIOSITY_FILTERS, RADIOSITY_METHODS


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "radiosity",
        help="instant radiosity of a lit scene with virtual point lights, interleaved over a tile",
        description="Render a scene with an area light (built-in 'cornell' or 'soft-shadows', or a .json "
        "scene with \"area_light\") by instant radiosity: VPLs from quasi-random light paths, one shadow "
        "map each. 'all' shades every pixel with every VPL (the cost reference), 'accumulation' every "
        "pixel with the same VPLS/TILE^2, 'interleaved' each pixel class of the TILE x TILE tile with "
        "its own VPLS/TILE^2; the discontinuity filter then averages irradiance over the tile where "
        "depth and normal agree. --metrics compares against the 'all' image.",
        epilog="example: gridweave radiosity cornell --vpls 256 --tile 4 --method interleaved "
        "--size 512x512 -o cornell.png --metrics cornell.json",
    )
    p.add_argument("scene", help="built-in name or .json scene file with an area light")
    p.add_argument("--vpls", type=int, default=256, help="number of virtual point lights N (default 256)")
    p.add_argument("--tile", type=int, default=4, help="tile side m: m^2 pixel classes (default 4)")
    p.add_argument("--method", default="interleaved", choices=RADIOSITY_METHODS)
    p.add_argument("--filter", default="discontinuity", choices=RADIOSITY_FILTERS)
    p.add_argument("--size", default="512x512", help="image size WxH (default 512x512)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--clamp", type=float, default=DEFAULT_CLAMP,
                   help="geometry-term distance floor, fraction of the scene diagonal "
                   f"(default {DEFAULT_CLAMP}; 0: none)")
    p.add_argument("-o", "--output", help="image file (.png sRGB 8-bit, .exr linear, .npy)")
    p.add_argument("--metrics", help="write metrics against the 'all' image (JSON)")
    p.add_argument("--no-flip", action="store_true", help="skip the FLIP metric")
    p.add_argument("--quiet", action="store_true")
    from gridweave.gpu import add_backend_argument

    add_backend_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from gridweave import metrics
    from gridweave.io import images
    from gridweave.io.atomic import atomic_path
    from gridweave.lights import radiosity
    from gridweave.render import Scene

    if not (args.output or args.metrics):
        raise UsageError("nothing to write: give -o OUT.png and/or --metrics M.json")
    for opt, exts in (("output", (".png", ".exr", ".npy")), ("metrics", (".json",))):
        v = getattr(args, opt)
        if v and Path(v).suffix.lower() not in exts:
            raise UsageError(f"--{opt} {v}: the file must end in {' or '.join(exts)}")
    scene = Scene(args.scene)
    if not scene.lit:
        raise UsageError(f"scene {scene.name!r} has no area light (try 'cornell' or 'soft-shadows')")
    kw = dict(vpls=args.vpls, tile=args.tile, size=args.size, seed=args.seed, clamp=args.clamp, backend=args.backend)
    status(f"radiosity of {scene.name} ({args.method}, {args.vpls} VPLs, tile {args.tile}, {args.size})", args.quiet)
    t0 = time.perf_counter()
    with NativeBar("radiosity", args.quiet) as bar:
        img = radiosity(scene, method=args.method, filter=args.filter, progress=bar, **kw)
    seconds = time.perf_counter() - t0
    info: dict[str, Any] | None = None
    if args.metrics:
        status("computing the 'all' image", args.quiet)
        t1 = time.perf_counter()
        with NativeBar("all VPLs", args.quiet) as bar:
            ref = radiosity(scene, method="all", filter="none", progress=bar, **kw)
        info = {
            "scene": scene.name, "method": args.method, "vpls": args.vpls, "tile": args.tile,
            "filter": args.filter, "size": [img.shape[1], img.shape[0]], "seed": args.seed, "clamp": args.clamp,
            "render_seconds": seconds, "reference_seconds": time.perf_counter() - t1,
            "reference": f"all {args.vpls} VPLs in every pixel, no filter",
            **metrics.compare(img, ref, flip=not args.no_flip),
        }
    # every result is computed before any file is written
    if args.output:
        images.save_image(args.output, img)
    if info is not None:
        with atomic_path(args.metrics) as tmp:
            tmp.write_text(json.dumps(info, indent=2))
    if not args.quiet:
        msg = f"{scene.name}: {args.method} radiosity, {args.vpls} VPLs in {seconds:.3f} s"
        if info is not None:
            msg += f"; visible_rmse {info['visible_rmse']:.4f} against all ({info['reference_seconds']:.3f} s)"
        print(msg)
    return 0
