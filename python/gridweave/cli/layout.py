"""``gridweave layout --pattern KIND -n N --tile T --size WxH [--plot OUT.png] [--json]``."""

from __future__ import annotations

import argparse
import json

import numpy as np

from gridweave import pointio
from gridweave.layout import Layout, parse_size, parse_tile


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "layout",
        help="an interleaving layout: grids, per-pixel counts, a picture",
        description="Repeat a basis pattern over a tile on an image; report the grids and "
        "per-pixel sample counts, and draw the samples over the pixel graph paper.",
        epilog="example: gridweave layout --pattern blue-noise -n 16 --tile 2 --size 8x8 --plot layout.png",
    )
    p.add_argument("--pattern", default="blue-noise", help="pattern kind or a point file")
    p.add_argument("-n", type=int, default=16, help="basis samples (with a kind)")
    p.add_argument("-d", "--dims", type=int, default=2, help="dimension (with a kind)")
    p.add_argument("-s", "--seed", type=int, default=0)
    p.add_argument("--tile", default="2", help="tile M or TXxTY in pixels, real (default 2)")
    p.add_argument("--size", default="8x8", help="image size WxH (default 8x8)")
    p.add_argument("--plot", help="draw the layout (PNG)")
    p.add_argument("--emphasize", type=int, default=0, help="the grid drawn in red")
    p.add_argument("--json", action="store_true", help="print grids and counts as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from gridweave import patterns

    if Path(args.pattern).suffix.lower() in pointio.FORMATS:
        pts = pointio.read_points(args.pattern)[0]
    else:
        pts = patterns.generate(args.pattern, args.n, args.dims, args.seed)
    lay = Layout(pts, parse_tile(args.tile), parse_size(args.size))
    counts = lay.counts()
    info = {
        "basis_samples": int(len(pts)),
        "tile": list(lay.tile or ()),
        "size": list(lay.size),
        "samples": int(lay.sample_count),
        "counts_min": int(counts.min()),
        "counts_max": int(counts.max()),
        "counts_mean": float(counts.mean()),
    }
    if args.plot:
        from gridweave.plots import save_layout

        save_layout(args.plot, lay, args.emphasize)
    if args.json:
        g = lay.grids
        info["grids"] = [
            {"offset": o.tolist(), "size": s.tolist(), "extra": e.tolist()}
            for o, s, e in zip(g.offsets, g.sizes, g.extra, strict=True)
        ]
        info["counts"] = counts.tolist()
        print(json.dumps(info))
    else:
        print(f"{lay}: {info['samples']} samples, per pixel {info['counts_min']}..{info['counts_max']} "
              f"(mean {info['counts_mean']:.3f})")
        if counts.min() != counts.max():
            print(f"unequal per-pixel counts: {np.bincount(counts.ravel()).tolist()} pixels with 0, 1, ... samples")
    return 0
