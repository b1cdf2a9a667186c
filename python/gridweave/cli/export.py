"""``gridweave export PATTERN --tile 4 --format FMT [-o FILE]``: a tile's per-pixel sample
positions (or, with ``--depth``, one depth offset per pixel class) for real-time engines."""

from __future__ import annotations

import argparse
import json
import sys
import textwrap

from gridweave import export


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "export",
        help="per-pixel sample tables for shaders and sample-position hardware",
        description=textwrap.fill(
        "Write the tile's per-pixel sample positions as shader constant arrays "
        "(glsl, hlsl, wgsl), JSON, a data texture (png: 16-bit linear, exr: float; texel "
        "(x*S+k, y) = sample k of tile pixel (x, y), RG offset, B first further dimension, A valid) "
        "or tables for programmable sample positions (vk-sample-locations, d3d12-sample-positions: "
        "1x1 or 2x2 pixel grids, 1/16-pixel positions, a C header, or JSON when -o ends in .json). "
        "With --depth: one depth offset per pixel class (interleaved volume slicing).", 90),
        epilog="example: gridweave export blue-noise --tile 4 --spp 4 --format glsl -o samples.glsl\n"
        "example: gridweave export jittered --tile 2 --spp 4 --format d3d12-sample-positions -o pos.h\n"
        "example: gridweave export jittered --tile 4 -d 3 --depth --format wgsl -o depth.wgsl",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("pattern", help="a pattern kind or a point file (.txt, .bin, .npy, .json, ...)")
    p.add_argument("--tile", default="4", help="tile M or TXxTY, whole pixels (default 4)")
    p.add_argument("--format", dest="fmt", default="glsl", choices=export.FORMATS, help="output format (default glsl)")
    p.add_argument("-n", type=int, default=None, help="basis samples (with a kind)")
    p.add_argument("--spp", type=int, default=None, help="samples per pixel (with a kind: n = spp*Tx*Ty; default 4)")
    p.add_argument("-d", "--dims", type=int, default=None,
                   help="pattern dimension (with a kind; default 2, 3 with --depth)")
    p.add_argument("-s", "--seed", type=int, default=0, help="seed (default 0)")
    p.add_argument("--depth", action="store_true", help="export one depth offset per pixel class instead of positions")
    p.add_argument("-o", "--output", default=None, help="output file, or - for stdout (default PATTERN-TXxTY.EXT)")
    p.add_argument("--json", action="store_true", help="print a summary as JSON")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    tile = export.whole_tile(args.tile)
    if args.depth and args.n is None and args.spp is None and args.dims is None:
        # the offsets `gridweave volume --offsets KIND --seed S` renders with, when built in
        table = export.volume_depth_table(args.pattern, tile, args.seed)
        if table is not None:
            return _write(args, table, tile)
    dims = args.dims if args.dims is not None else (3 if args.depth else 2)
    n = args.n
    if args.depth and n is None and args.spp is None:
        n = tile[0] * tile[1]  # one sample per pixel class
    pts, source = export.basis_pattern(args.pattern, tile, n=n, spp=args.spp, dims=dims, seed=args.seed)
    table = export.depth_table(pts, tile, source) if args.depth else export.tile_table(pts, tile, source)
    return _write(args, table, tile)


def _write(args: argparse.Namespace, table: export.TileTable | export.DepthTable, tile: tuple[int, int]) -> int:
    out = args.output or export.default_output(args.pattern, args.fmt, tile, args.depth)
    summary = export.export(table, args.fmt, None if out == "-" else out)
    if out == "-":
        sys.stdout.write(summary.pop("text"))
        return 0
    if args.json:
        print(json.dumps(summary))
    elif not args.quiet:
        what = (f"{summary['depth_offsets']} depth offsets" if args.depth else
                f"{summary['samples']} samples, {summary['spp_min']}..{summary['spp_max']} per pixel")
        extra = (f", quantization error <= {summary['max_quantization_error_px']:.4f} px"
                 if "max_quantization_error_px" in summary else "")
        print(f"{args.fmt}: {what} on a {tile[0]}x{tile[1]} tile{extra} -> {out}")
    return 0
